"""1-D viscous diffusion of an initial profile: the references for the numerical viscosity.

An inviscid scene should keep its initial profile. Whatever it loses is read as diffusion
by a viscosity nu_num: the nu for which the exact viscous evolution of the initial profile,
with the scene's boundary conditions, best matches the measured profiles (:func:`fit_nu`).

* :func:`channel`: u_t = nu u_yy between slip plates (du/dy = 0 at both), by a cosine series.
* :func:`annulus`: u_t = nu (u_rr + u_r / r - u / r^2) between slip cylinders (zero shear stress,
  d(u/r)/dr = 0, at both), by a conservative finite-volume discretisation, exact in time.

Both solvers take ``u0`` either as samples at the points where the answer is wanted (NaN samples
are dropped; the rest are interpolated linearly onto a fine grid, held constant beyond the
outermost samples, which agrees with the zero-gradient walls) or as a callable ``u0(s)``
evaluated on the fine grid directly.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.fft import dct
from scipy.linalg import eigh_tridiagonal
from scipy.optimize import minimize_scalar

# exp(-40) ~ 4e-18: modes damped beyond this cannot change a double-precision answer.
_MAX_DAMPING = 40.0


def _samples(y, u0, grid, transform=None):
    """The initial profile on ``grid``: u0(grid) if callable, else interpolated from (y, u0)."""
    if callable(u0):
        v = np.asarray(u0(grid), float)
        return np.broadcast_to(v, grid.shape).copy()
    y = np.asarray(y, float).ravel()
    v = np.asarray(u0, float).ravel()
    if y.shape != v.shape:
        raise ValueError(f"u0 has {v.size} samples for {y.size} points")
    ok = np.isfinite(y) & np.isfinite(v)
    if not ok.any():
        raise ValueError("u0 has no finite sample")
    y, v = y[ok], v[ok]
    order = np.argsort(y, kind="stable")
    y, v = y[order], v[order]
    if transform is not None:
        v = transform(y, v)
    return np.interp(grid, y, v)


def channel(y, u0, nu: float, t: float, y_lo: float, y_hi: float,
            n_fine: int = 4096) -> np.ndarray:
    """u(y, t) for u_t = nu u_yy on [y_lo, y_hi] with du/dy = 0 at both walls (slip plates).

    The Neumann eigenfunctions give the exact evolution of the (interpolated) initial profile:

        u(y, t) = sum_k a_k exp(-nu (k pi / L)^2 t) cos(k pi (y - y_lo) / L),   L = y_hi - y_lo,
        a_0 = (1/L) int u0 ds,   a_k = (2/L) int u0(s) cos(k pi (s - y_lo) / L) ds,

    with the a_k by the midpoint rule on ``n_fine`` cells (a DCT-II). The mean, a_0, is
    conserved exactly. Modes damped by more than exp(-40) are dropped. ``nu == 0`` or
    ``t == 0`` return the initial profile at ``y`` unchanged.
    """
    y = np.asarray(y, float)
    L = float(y_hi) - float(y_lo)
    if not L > 0.0:
        raise ValueError(f"need y_hi > y_lo, got {y_lo}, {y_hi}")
    if nu < 0.0 or t < 0.0:
        raise ValueError(f"need nu >= 0 and t >= 0, got nu={nu}, t={t}")
    if nu == 0.0 or t == 0.0:
        return _samples(y, u0, y.ravel()).reshape(y.shape)
    s = y_lo + (np.arange(n_fine) + 0.5) * (L / n_fine)
    a = dct(_samples(y, u0, s), type=2) / n_fine
    a[0] *= 0.5
    k = np.arange(n_fine)
    lam = nu * (k * np.pi / L) ** 2 * t
    keep = lam < _MAX_DAMPING
    a, k, lam = a[keep], k[keep], lam[keep]
    modes = np.cos(np.multiply.outer(y.ravel() - y_lo, k * np.pi / L))
    return (modes @ (a * np.exp(-lam))).reshape(y.shape)


def annulus_cells(r_in: float, r_out: float, n_cells: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres r_i of the annulus grid and their weights V_i = (r_{i+1/2}^4 - r_{i-1/2}^4) / 4.

    sum_i V_i u_i / r_i is the discrete total angular momentum int u r^2 dr that
    :func:`annulus` conserves to round-off (evaluate the solution at the centres to use it).
    """
    faces = np.linspace(float(r_in), float(r_out), n_cells + 1)
    return 0.5 * (faces[:-1] + faces[1:]), 0.25 * np.diff(faces ** 4)


@lru_cache(maxsize=32)
def _annulus_modes(r_in: float, r_out: float, n_cells: int):
    """Eigen-decomposition of the annulus operator, which depends on the geometry only.

    With omega = u / r the azimuthal momentum equation is the conservation law

        r^3 d(omega)/dt = nu d/dr (r^3 d(omega)/dr),    (r^2 * shear stress = r^3 d(omega)/dr),

    discretised by finite volumes: V_i d(omega_i)/dt = F_{i+1/2} - F_{i-1/2} with
    F_{i+1/2} = nu r_{i+1/2}^3 (omega_{i+1} - omega_i) / dr and F = 0 at both walls. In the
    symmetric form (V^1/2 omega) the operator is a symmetric tridiagonal matrix: its
    eigenvectors give the exact exponential in time, for every nu and t from one decomposition.
    """
    faces = np.linspace(r_in, r_out, n_cells + 1)
    rc = 0.5 * (faces[:-1] + faces[1:])
    vol = 0.25 * np.diff(faces ** 4)
    g = faces[1:-1] ** 3 / np.diff(rc)  # interior face conductances (per unit nu)
    diag = np.zeros(n_cells)
    diag[:-1] -= g
    diag[1:] -= g
    sq = np.sqrt(vol)
    off = g / (sq[:-1] * sq[1:])
    lam, vec = eigh_tridiagonal(diag / vol, off)
    # The constant-omega (solid-body) mode is exactly in the null space; round-off leaves its
    # eigenvalue at ~1e-16 either side of 0, and a positive one would grow without bound.
    lam = np.minimum(lam, 0.0)
    return rc, vol, sq, lam, vec


def annulus(r, u0, nu: float, t: float, r_in: float, r_out: float,
            n_cells: int = 400) -> np.ndarray:
    """u_theta(r, t) for u_t = nu (u_rr + u_r / r - u / r^2) between slip cylinders.

    Zero shear stress at both walls, r d(u/r)/dr = 0 at r_in and r_out. Written for
    omega = u / r the equation is the angular-momentum conservation law

        r^3 omega_t = nu (r^3 omega_r)_r,

    solved by finite volumes on ``n_cells`` uniform cells (see :func:`annulus_cells`) and an
    exact exponential in time (eigen-decomposition of the symmetric tridiagonal operator).
    So int u r^2 dr is conserved to round-off, solid-body rotation u = omega r is an exact steady
    state, and t -> infinity gives the solid-body rotation with the initial angular momentum.
    The answer is second-order accurate in dr. ``nu == 0`` or ``t == 0`` return the initial
    profile at ``r`` unchanged. Output points beyond the outermost cell centres take the
    end cells' omega (zero gradient, as the walls require).
    """
    r = np.asarray(r, float)
    if not r_out > r_in > 0.0:
        raise ValueError(f"need r_out > r_in > 0, got {r_in}, {r_out}")
    if nu < 0.0 or t < 0.0:
        raise ValueError(f"need nu >= 0 and t >= 0, got nu={nu}, t={t}")
    if nu == 0.0 or t == 0.0:
        return _samples(r, u0, r.ravel()).reshape(r.shape)
    rc, vol, sq, lam, vec = _annulus_modes(float(r_in), float(r_out), int(n_cells))
    if callable(u0):
        omega0 = _samples(r, u0, rc) / rc
    else:
        # Interpolating omega rather than u keeps a sampled solid-body profile exactly solid.
        omega0 = _samples(r, u0, rc, transform=lambda s, v: v / s)
    # The solid-body part (the angular-momentum mean of omega) is carried exactly and only the
    # rest is evolved: the eigenvectors are orthogonal to the null mode only to round-off, which
    # would otherwise let a solid-body profile drift by ~1e-12 and the momentum by as much.
    omega_bar = np.sum(vol * omega0) / np.sum(vol)
    w = vec @ (np.exp(lam * (nu * t)) * (vec.T @ (sq * (omega0 - omega_bar))))
    dev = w / sq
    omega = omega_bar + (dev - np.sum(vol * dev) / np.sum(vol))
    return (r.ravel() * np.interp(r.ravel(), rc, omega)).reshape(r.shape)


def fit_nu(solver, coord, u0, times, profiles, *solver_args,
           bracket: tuple[float, float] = (1e-7, 10.0), n_scan: int = 25,
           **solver_kwargs) -> dict:
    """The numerical viscosity: the nu >= 0 whose diffusion of u0 best matches the profiles.

        nu_num = argmin_{nu >= 0}  sum_{i, j} (solver(coord, u0, nu, t_i, *args)_j - u_{ij})^2

    over every time t_i > 0 and every finite bin j. ``solver`` is :func:`channel` (args
    y_lo, y_hi) or :func:`annulus` (args r_in, r_out), or anything with that call signature;
    ``u0`` is the initial profile at ``coord`` (or a callable). The search scans log10 nu over
    ``bracket`` on ``n_scan`` points, refines the best by a bounded minimize_scalar around it,
    and compares with nu = 0 (no diffusion), which wins ties.

    Returns ``dict(nu_num, rms, n_points, at_bound)``; ``at_bound`` is True when the optimum sits
    at the top of the bracket (the profiles decayed more than the bracket can describe).
    """
    coord = np.asarray(coord, float)
    times = np.atleast_1d(np.asarray(times, float))
    profiles = np.atleast_2d(np.asarray(profiles, float))
    if profiles.shape[0] != times.size:
        raise ValueError(f"profiles has {profiles.shape[0]} rows for {times.size} times")
    use = times > 0.0
    times, profiles = times[use], profiles[use]
    ok = np.isfinite(profiles)
    n = int(ok.sum())
    if n == 0:
        return dict(nu_num=np.nan, rms=np.nan, n_points=0, at_bound=False)

    def cost(nu):
        c = 0.0
        for t, row, m in zip(times, profiles, ok):
            model = solver(coord, u0, nu, float(t), *solver_args, **solver_kwargs)
            c += float(np.sum((np.asarray(model).ravel()[m.ravel()] - row.ravel()[m.ravel()]) ** 2))
        return c

    lo, hi = np.log10(bracket[0]), np.log10(bracket[1])
    grid = np.linspace(lo, hi, n_scan)
    scan = np.array([cost(10.0 ** g) for g in grid])
    k = int(np.argmin(scan))
    # The scan brackets the minimum to one grid step either side; refine inside that interval.
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, n_scan - 1)]
    res = minimize_scalar(lambda g: cost(10.0 ** g), bounds=(a, b), method="bounded",
                          options=dict(xatol=1e-6))
    best_g, best_c = (float(res.x), float(res.fun)) if res.fun <= scan[k] else (grid[k], scan[k])
    c0 = cost(0.0)
    if c0 <= best_c:
        return dict(nu_num=0.0, rms=float(np.sqrt(c0 / n)), n_points=n, at_bound=False)
    return dict(nu_num=float(10.0 ** best_g), rms=float(np.sqrt(best_c / n)), n_points=n,
                at_bound=bool(best_g >= hi - 1e-3))


def judged(fit: dict, max_rms: float, speed: float) -> tuple[dict, list[str]]:
    """A :func:`fit_nu` result as a scene's metrics: nu_num and its rms, or, where the rms
    exceeds ``max_rms`` times the scene's reference ``speed``, no nu_num and the flag and
    warning that say the profile is not diffusive."""
    if fit["rms"] <= max_rms * speed:
        return {"nu_num": fit["nu_num"], "nu_num_rms": fit["rms"]}, []
    return ({"nu_num": None, "nu_num_rms": fit["rms"], "nu_num_flag": "not diffusive"},
            [f"nu_num: not given: the diffusion fit's rms residual {fit['rms']:.3g} U exceeds "
             f"scene.fit_max_rms = {max_rms:g} U: the profile is not diffusive"])
