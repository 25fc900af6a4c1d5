"""Effective viscosity from Rayleigh flow (Stokes' first problem).

A plate at y = y0 starts moving at U at t = 0 under fluid at rest; the exact solution is

    u(y, t) = U erfc((y - y0) / (2 sqrt(nu t)))     (y > y0),      u = U  (y <= y0).

Three estimates of the viscosity the scheme actually has:

* :func:`fit_erfc`: least squares of that profile against the measured x-averaged profiles,
  all times jointly, with the wall position y0 fitted or fixed (the fitted viscosity depends
  strongly on where the wall surface is taken to be, so both should be reported).
* :func:`delta_thickness` + :func:`nu_from_delta`: the paper's estimate from the thickness
  delta where u falls to 0.01 U, delta = 2 erfcinv(0.01) sqrt(nu t) = 3.6428 sqrt(nu t).
* :func:`momentum_flux_nu`: the momentum that crosses planes inside the fluid against the
  velocity gradient there, which needs no wall position and no erfc shape at all, and so can
  tell a viscosity that varies across the layer (its inner and outer halves separately).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares
from scipy.special import erfc, erfcinv

# The bracket of the initial grid search over log nu (normalised units: h = U = 1).
_LOG_NU_SCAN = np.linspace(np.log(1e-5), np.log(1e3), 49)
_LOG_NU_BOUNDS = (np.log(1e-10), np.log(1e6))


def erfc_profile(y, t, nu, U, y0=0.0):
    """u = U erfc(max(y - y0, 0) / (2 sqrt(nu t))): the Stokes first-problem profile."""
    z = np.maximum(np.asarray(y, float) - y0, 0.0) / (2.0 * np.sqrt(nu * t))
    return U * erfc(z)


def fit_erfc(y, times, profiles, U: float, wall_offset: float | None = None,
             offset_bounds: tuple[float, float] = (-2.0, 2.0)) -> dict:
    """Fit nu (and the wall offset y0) of u = U erfc((y - y0) / (2 sqrt(nu t))) to profiles.

    ``y`` holds the bin centres (n_bins,) or one row per time (n_times, n_bins), measured from
    the caller's reference wall position; ``profiles`` is (n_times, n_bins). The residuals

        r_{ij} = U erfc(max(y_j - y0, 0) / (2 sqrt(nu t_i))) - u_{ij}

    are minimised jointly over every time with t > 0 and every finite bin
    (scipy.optimize.least_squares). nu is fitted as log nu, so it stays positive; y0 is fitted
    within ``offset_bounds`` when ``wall_offset`` is None and held at ``wall_offset`` otherwise.

    Returns ``dict(nu_eff, wall_offset, rms, n_points, success)``; rms is the root mean square
    residual at the optimum. With no usable point every number is NaN and n_points is 0.
    """
    times = np.atleast_1d(np.asarray(times, float))
    profiles = np.atleast_2d(np.asarray(profiles, float))
    if profiles.shape[0] != times.size:
        raise ValueError(f"profiles has {profiles.shape[0]} rows for {times.size} times")
    yy = np.broadcast_to(np.asarray(y, float), profiles.shape)
    tt = np.broadcast_to(times[:, None], profiles.shape)
    ok = (tt > 0.0) & np.isfinite(profiles) & np.isfinite(yy)
    yv, tv, uv = yy[ok], tt[ok], profiles[ok]
    n = int(uv.size)
    fixed = wall_offset is not None
    if n == 0:
        return dict(nu_eff=np.nan, wall_offset=float(wall_offset) if fixed else np.nan,
                    rms=np.nan, n_points=0, success=False)

    def residual(p):
        y0 = float(wall_offset) if fixed else p[1]
        return erfc_profile(yv, tv, np.exp(p[0]), U, y0) - uv

    # A grid search first: the misfit is flat in log nu far from the optimum (profiles all 0 or
    # all U), where a local solver started at a poor guess would stall.
    y0_start = float(wall_offset) if fixed else float(np.clip(0.0, *offset_bounds))
    costs = [np.sum(residual(np.array([s, y0_start])) ** 2) for s in _LOG_NU_SCAN]
    start = [_LOG_NU_SCAN[int(np.argmin(costs))]]
    lo, hi = [_LOG_NU_BOUNDS[0]], [_LOG_NU_BOUNDS[1]]
    if not fixed:
        start.append(y0_start)
        lo.append(offset_bounds[0])
        hi.append(offset_bounds[1])
    res = least_squares(residual, np.array(start), bounds=(lo, hi), x_scale=1.0)
    y0 = float(wall_offset) if fixed else float(res.x[1])
    return dict(nu_eff=float(np.exp(res.x[0])), wall_offset=y0,
                rms=float(np.sqrt(np.mean(res.fun ** 2))), n_points=n,
                success=bool(res.success))


def delta_thickness(y, u, U: float, frac: float = 0.01) -> float:
    """Boundary-layer thickness: the first y, scanning outward from the wall, where u = frac U.

        delta = y_{k-1} + (frac - s_{k-1}) (y_k - y_{k-1}) / (s_k - s_{k-1}),   s = u / U,

    with k the first bin (in increasing y, NaN bins skipped) where s_k <= frac, linearly
    interpolated from the bin before it. The wall is at small y (y = 0 at the caller's
    reference plane); if the first finite bin already lies at or below frac U, its y is
    returned (delta is then no larger than it). NaN if the profile never falls to frac U.
    """
    y = np.asarray(y, float).ravel()
    s = np.asarray(u, float).ravel() / U
    order = np.argsort(y, kind="stable")
    y, s = y[order], s[order]
    ok = np.isfinite(y) & np.isfinite(s)
    y, s = y[ok], s[ok]
    below = np.flatnonzero(s <= frac)
    if below.size == 0:
        return float("nan")
    k = int(below[0])
    if k == 0:
        return float(y[0])
    y1, y2, s1, s2 = y[k - 1], y[k], s[k - 1], s[k]
    return float(y1 + (frac - s1) * (y2 - y1) / (s2 - s1))


def nu_from_delta(delta, t, frac: float = 0.01):
    """Invert delta = 2 erfcinv(frac) sqrt(nu t):  nu = (delta / (2 erfcinv(frac)))^2 / t.

    2 erfcinv(0.01) = 3.6428. Works elementwise on arrays.
    """
    c = 2.0 * erfcinv(frac)
    out = (np.asarray(delta, float) / c) ** 2 / np.asarray(t, float)
    return float(out) if np.ndim(out) == 0 else out


def momentum_flux_nu(y, times, profiles) -> dict:
    """nu from the momentum flux through planes in the fluid, wherever the wall is.

    For u_t = nu u_yy the momentum above a plane y_p changes only by the viscous flux through it:

        M_p(t_2) - M_p(t_1) = -nu int_{t_1}^{t_2} du/dy (y_p, t) dt,    M_p = int_{y_p}^{top} u dy.

    With bins of width dy (centres ``y``, ascending, uniform), the planes lie between adjacent
    bins, M_p is the sum of the bins above times dy, du/dy the difference across the plane over
    dy, and the time integral the trapezoid rule between consecutive samples. nu is the least-
    squares ratio over every plane and interval (sum dM G / sum G^2 with G = -int du/dy dt), so
    the planes where the gradient is largest weigh most. ``nu_inner`` and ``nu_outer`` are the
    same ratio over the planes nearer and farther than the G^2-weighted median plane: a scheme
    whose numerical viscosity depends on the local shear shows them apart. Planes next to an
    empty (NaN) bin at any time are left out; an empty bin counts as u = 0 in the momentum
    above a plane (bins empty for a moment lie far out, where u is 0 anyway). Returns
    ``dict(nu, nu_inner, nu_outer, n_planes, y_planes, nu_planes)``: the last two are each
    plane's position and its own ratio, the viscosity profile across the layer (NaN where no
    plane carries a gradient).
    """
    y = np.asarray(y, float).ravel()
    times = np.asarray(times, float).ravel()
    u = np.atleast_2d(np.asarray(profiles, float))
    nan = dict(nu=np.nan, nu_inner=np.nan, nu_outer=np.nan, n_planes=0, y_planes=np.zeros(0),
               nu_planes=np.zeros(0))
    if times.size < 2 or y.size < 2:
        return nan
    dy = float(np.median(np.diff(y)))
    ok = np.all(np.isfinite(u), axis=0)
    uz = np.where(np.isfinite(u), u, 0.0)
    above = np.cumsum(uz[:, ::-1], axis=1)[:, ::-1] * dy  # M at the lower face of each bin
    m = above[:, 1:]  # plane p between bins p and p + 1: the bins above it
    grad = (uz[:, 1:] - uz[:, :-1]) / dy
    dt = np.diff(times)[:, None]
    dm = m[1:] - m[:-1]
    g = -0.5 * (grad[1:] + grad[:-1]) * dt  # -int du/dy dt over each interval
    keep = ok[1:] & ok[:-1]
    planes = (0.5 * (y[1:] + y[:-1]))[keep]
    dm, g = dm[:, keep], g[:, keep]
    if g.size == 0 or not np.any(g):
        return nan
    w = np.sum(g * g, axis=0)
    cum = np.cumsum(w) / np.sum(w)
    inner = np.arange(w.size) <= np.searchsorted(cum, 0.5)  # up to the median plane

    def ratio(sel):
        den = np.sum(g[:, sel] ** 2)
        return float(np.sum(dm[:, sel] * g[:, sel]) / den) if den > 0 else np.nan

    with np.errstate(invalid="ignore", divide="ignore"):
        per_plane = np.sum(dm * g, axis=0) / w
    return dict(nu=ratio(slice(None)), nu_inner=ratio(inner), nu_outer=ratio(~inner),
                n_planes=int(keep.sum()), y_planes=planes, nu_planes=per_plane)
