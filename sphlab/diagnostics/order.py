"""Local hexagonal order: the bond-orientational order parameter |psi_6|.

Density homogenisation drives particles into a close-packed (hexagonal) crystal, and sheared
layers of that crystal exchange momentum: numerical viscosity (the paper's Sec. 2.2). |psi_6|
makes the crystallisation visible: 1 on a perfect hexagonal lattice, 0 on a square one, and
of order 1 / sqrt(number of bonds) for random positions
(sqrt(pi) / 2 / sqrt(n) for n bonds of random direction).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..space import min_image
from .sampled import Diagnostic


@nb.njit(cache=True, parallel=True)
def _psi6(x, y, period, table, counts, n_fluid, cutoff):
    out = np.empty(n_fluid)
    c2 = cutoff * cutoff
    for i in nb.prange(n_fluid):
        re = 0.0
        im = 0.0
        nb_ = 0
        for k in range(counts[i]):
            j = table[i, k]
            dx = min_image(x[j] - x[i], period[0])
            dy = min_image(y[j] - y[i], period[1])
            d2 = dx * dx + dy * dy
            if d2 >= c2 or d2 == 0.0:
                continue
            theta = np.arctan2(dy, dx)
            re += np.cos(6.0 * theta)
            im += np.sin(6.0 * theta)
            nb_ += 1
        out[i] = np.sqrt(re * re + im * im) / nb_ if nb_ > 0 else np.nan
    return out


def psi6(x, y, period, table, counts, n_fluid: int, cutoff: float) -> np.ndarray:
    """|psi_6| of each of the first ``n_fluid`` particles.

        psi_6(a) = | (1 / n_a) sum_{b : 0 < |r_ab| < cutoff} exp(6 i theta_ab) |,

    theta_ab the angle of the minimum-image bond r_b - r_a, n_a the number of such bonds.
    ``table`` and ``counts`` are a neighbour list's dense (N, cap) rows and row lengths
    (:class:`sphlab.neighbors.NeighborList` ``.table``, ``.counts``), built with a radius of at
    least ``cutoff``; ``x``, ``y`` hold all N particles the table indexes (wall particles too:
    bonds to them count). A cutoff of about 1.5 spacings takes the six nearest neighbours of a
    hexagonal lattice of that spacing and the four of a square one. A particle with no bond
    inside the cutoff has no orientation: NaN.
    """
    x = np.ascontiguousarray(x, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    period = np.ascontiguousarray(period, dtype=np.float64)
    table = np.ascontiguousarray(table)
    counts = np.ascontiguousarray(counts)
    n_fluid = int(n_fluid)
    if not 0 <= n_fluid <= counts.size:
        raise ValueError(f"n_fluid={n_fluid} outside 0..{counts.size}")
    return _psi6(x, y, period, table, counts, n_fluid, float(cutoff))


def mean_psi6(x, y, period, table, counts, n_fluid: int, cutoff: float) -> float:
    """Mean of :func:`psi6` over the fluid particles that have at least one bond."""
    p = psi6(x, y, period, table, counts, n_fluid, cutoff)
    return float(np.nanmean(p)) if np.isfinite(p).any() else float("nan")


class Order(Diagnostic):
    """|psi_6| of the fluid at every sample, within 1.5 spacings (the first shell)."""

    name = "order"
    description = "bond-orientational order |psi_6| of the fluid (crystallisation)"

    def sample(self, st, scheme) -> dict:
        p = st.p
        return {"psi6": mean_psi6(p.x, p.y, st.period, st.nl.table, st.nl.counts, st.nf,
                                  1.5 * st.scene.params.dx)}

    def summary(self, rows, st) -> dict:
        return {"psi6_initial": rows[0]["psi6"], "psi6_final": rows[-1]["psi6"]}
