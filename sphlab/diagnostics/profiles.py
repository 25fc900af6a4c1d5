"""Binned profiles of particle fields: the x-averaged u(y) of the channels, u_theta(r) of the annulus.

Everything here is vectorised numpy (np.bincount does the per-bin sums), so a profile of a
million particles costs a few milliseconds and needs no compiled code.
"""

from __future__ import annotations

import numpy as np


def bin_edges(lo: float, hi: float, width: float) -> np.ndarray:
    """Uniform bin edges lo, lo + width, ..., covering [lo, hi].

        edges_k = lo + k * width,   k = 0 .. n,   n = ceil((hi - lo) / width)

    Every bin has the same width, so the last edge may lie slightly beyond ``hi`` when
    (hi - lo) is not a multiple of ``width`` (a partial last bin would average over a
    different area than the others). A relative tolerance of 1e-9 keeps round-off from
    adding an almost empty bin when (hi - lo) / width is an integer.
    """
    lo, hi, width = float(lo), float(hi), float(width)
    if not width > 0.0:
        raise ValueError(f"bin width must be positive, got {width}")
    if not hi > lo:
        raise ValueError(f"need hi > lo, got lo={lo}, hi={hi}")
    n = max(int(np.ceil((hi - lo) / width - 1e-9)), 1)
    return lo + width * np.arange(n + 1)


def bin_profile(coord, value, edges) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-bin mean of ``value`` over the particles whose ``coord`` falls in each bin.

        mean_k = sum_{i in bin k} value_i / count_k,   bin k = [edges_k, edges_{k+1})

    The last bin is closed on the right, so a particle exactly on ``edges[-1]`` is counted;
    particles outside [edges_0, edges_-1] are dropped. Returns ``(centers, mean, count)``,
    with ``mean`` NaN where a bin is empty (so fits can skip it rather than read a zero).
    """
    coord = np.asarray(coord, float).ravel()
    value = np.asarray(value, float).ravel()
    edges = np.asarray(edges, float)
    if coord.shape != value.shape:
        raise ValueError(f"coord and value differ in size: {coord.size} vs {value.size}")
    nbin = edges.size - 1
    if nbin < 1:
        raise ValueError("need at least two edges")
    idx = np.searchsorted(edges, coord, side="right") - 1
    idx[coord == edges[-1]] = nbin - 1
    keep = (idx >= 0) & (idx < nbin) & np.isfinite(value)
    idx = idx[keep]
    count = np.bincount(idx, minlength=nbin)
    total = np.bincount(idx, weights=value[keep], minlength=nbin)
    mean = np.full(nbin, np.nan)
    filled = count > 0
    mean[filled] = total[filled] / count[filled]
    centers = 0.5 * (edges[:-1] + edges[1:])
    return centers, mean, count


def azimuthal_velocity(x, y, vx, vy, cx: float, cy: float) -> tuple[np.ndarray, np.ndarray]:
    """Radius and azimuthal velocity about the centre (cx, cy), counter-clockwise positive.

        r = |x - c|,   u_theta = ((x - cx) v_y - (y - cy) v_x) / r

    A particle exactly at the centre has no azimuthal direction: u_theta = 0 there.
    """
    dx = np.asarray(x, float) - cx
    dy = np.asarray(y, float) - cy
    r = np.hypot(dx, dy)
    cross = dx * np.asarray(vy, float) - dy * np.asarray(vx, float)
    u_theta = np.divide(cross, r, out=np.zeros_like(r), where=r > 0.0)
    return r, u_theta
