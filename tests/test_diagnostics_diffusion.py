"""1-D diffusion references against exact modes, conservation laws and independent solvers."""

import numpy as np
import pytest
from scipy.integrate import trapezoid
from scipy.linalg import solve_banded
from scipy.optimize import brentq
from scipy.special import jv, yv

from sphlab.diagnostics.diffusion import annulus, annulus_cells, channel, fit_nu

H = 37.68
C1, C2 = -2.84e-3, 1.07e-1
Y = np.arange(0.25, H, 0.5)


def parabola(y):
    return C1 * y ** 2 + C2 * y


# ---------------------------------------------------------------- channel

@pytest.mark.parametrize("k", [1, 3])
def test_channel_cosine_mode_decays_exactly(k):
    nu, t = 0.05, 300.0
    kk = k * np.pi / H
    mode = lambda s: np.cos(kk * s)  # noqa: E731
    u = channel(Y, mode, nu, t, 0.0, H)
    assert np.allclose(u, np.exp(-nu * kk ** 2 * t) * mode(Y), atol=1e-10)
    # From samples (linear interpolation onto the fine grid): close, not exact.
    ys = np.linspace(0.0, H, 400)
    u = channel(ys, mode(ys), nu, t, 0.0, H)
    assert np.allclose(u, np.exp(-nu * kk ** 2 * t) * mode(ys), atol=1e-4)


def test_channel_conserves_mean_and_relaxes_to_it():
    s = (np.arange(2000) + 0.5) * H / 2000
    exact_mean = C1 * H ** 2 / 3 + C2 * H / 2
    for t in (10.0, 500.0, 5000.0):
        assert channel(s, parabola, 0.02, t, 0.0, H).mean() == pytest.approx(exact_mean, rel=1e-6)
    late = channel(Y, parabola, 1.0, 1e4, 0.0, H)
    assert np.allclose(late, exact_mean, atol=1e-12)


def test_channel_zero_time_or_viscosity_returns_initial():
    assert np.array_equal(channel(Y, parabola(Y), 0.0, 100.0, 0.0, H), parabola(Y))
    assert np.array_equal(channel(Y, parabola(Y), 0.1, 0.0, 0.0, H), parabola(Y))


def crank_nicolson_channel(u0, nu, t, L, n=600, steps=2400):
    """Independent reference: cell-centred FD, mirror ghosts at the walls, Crank-Nicolson."""
    dy = L / n
    yc = (np.arange(n) + 0.5) * dy
    u = u0(yc)
    a = nu * (t / steps) / dy ** 2
    lap = np.zeros((3, n))
    lap[0, 1:] = 1.0
    lap[2, :-1] = 1.0
    lap[1, :] = -2.0
    lap[1, 0] = lap[1, -1] = -1.0  # du/dy = 0: the ghost equals the first cell
    lhs = np.zeros_like(lap)
    lhs[:] = -0.5 * a * lap
    lhs[1] += 1.0
    for _ in range(steps):
        rhs = u.copy()
        rhs[1:-1] += 0.5 * a * (u[2:] - 2 * u[1:-1] + u[:-2])
        rhs[0] += 0.5 * a * (u[1] - u[0])
        rhs[-1] += 0.5 * a * (u[-2] - u[-1])
        u = solve_banded((1, 1), lhs, rhs)
    return yc, u


def test_channel_parabola_matches_independent_finite_differences():
    nu, t = 0.02, 2400.0
    yc, ref = crank_nicolson_channel(parabola, nu, t, H)
    u = channel(yc, parabola, nu, t, 0.0, H)
    assert np.max(np.abs(u - ref)) < 2e-5
    assert np.max(np.abs(u - parabola(yc))) > 0.1  # the test is not trivially passing


# ---------------------------------------------------------------- annulus

A, B = 26.0, 52.0


def vortex(r):
    return 26.0 / r


def angular_momentum(u, rc, vol):
    return np.sum(vol * u / rc)


def test_annulus_conserves_angular_momentum():
    rc, vol = annulus_cells(A, B, 400)
    L0 = angular_momentum(vortex(rc), rc, vol)
    rf = np.linspace(A, B, 4001)
    Lf0 = trapezoid(vortex(rf) * rf ** 2, rf)
    for nu, t in [(0.01, 100.0), (0.1, 1000.0), (1.0, 1e5)]:
        u = annulus(rc, vortex, nu, t, A, B, n_cells=400)
        assert angular_momentum(u, rc, vol) == pytest.approx(L0, rel=1e-12)
        # Independently of the discrete weights: int u r^2 dr on a fine grid.
        uf = annulus(rf, vortex, nu, t, A, B, n_cells=400)
        assert trapezoid(uf * rf ** 2, rf) == pytest.approx(Lf0, rel=2e-5)


def test_annulus_converges_to_solid_body_rotation():
    omega = 2 * 26.0 / (A ** 2 + B ** 2)  # int (26/r) r^2 dr / int r^3 dr
    r = np.linspace(A, B, 53)
    u = annulus(r, vortex, 1.0, 1e5, A, B)
    assert np.allclose(u, omega * r, rtol=1e-4)
    # Not there yet at moderate nu t: the profile still falls with r somewhere.
    mid = annulus(r, vortex, 0.01, 100.0, A, B)
    assert np.max(np.abs(mid - omega * r)) > 0.1


def test_annulus_solid_body_is_stationary():
    r = np.linspace(A + 0.5, B - 0.5, 40)
    for u0 in (0.03 * r, lambda s: 0.03 * s):
        u = annulus(r, u0, 0.5, 1e4, A, B)
        assert np.allclose(u, 0.03 * r, rtol=1e-12, atol=0)


def bessel_mode():
    """First decaying mode: u = J1(kr) Y2(ka) - Y1(kr) J2(ka), r u' - u = 0 at r = a and r = b."""
    det = lambda k: jv(2, k * A) * yv(2, k * B) - jv(2, k * B) * yv(2, k * A)  # noqa: E731
    ks = np.linspace(0.02, 1.0, 2000)
    d = det(ks)
    i = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]
    k = brentq(det, ks[i], ks[i + 1], xtol=1e-14)
    return k, lambda r: jv(1, k * r) * yv(2, k * A) - yv(1, k * r) * jv(2, k * A)


def test_annulus_bessel_eigenmode_decays_at_its_rate():
    k, mode = bessel_mode()
    nu = 0.1
    t = 1.0 / (nu * k ** 2)  # one e-folding
    r = np.linspace(A, B, 60)
    u = annulus(r, mode, nu, t, A, B, n_cells=400)
    amp = np.max(np.abs(mode(r)))
    assert np.max(np.abs(u - np.exp(-1.0) * mode(r))) < 1e-4 * amp
    # A decay rate off by 1 % would fail.
    assert np.max(np.abs(np.exp(-1.01) * mode(r) - np.exp(-1.0) * mode(r))) > 1e-3 * amp


def test_annulus_grid_convergence():
    r = np.linspace(A, B, 40)
    nu, t = 0.05, 500.0
    coarse = annulus(r, vortex, nu, t, A, B, n_cells=100)
    fine = annulus(r, vortex, nu, t, A, B, n_cells=200)
    finest = annulus(r, vortex, nu, t, A, B, n_cells=400)
    e1, e2 = np.max(np.abs(coarse - finest)), np.max(np.abs(fine - finest))
    assert e2 < 1e-4
    assert 2.5 < e1 / e2 < 6.0  # second order: halving dr quarters the error (3 with Richardson)


# ---------------------------------------------------------------- fit_nu

def test_fit_nu_channel_recovers_nu():
    rng = np.random.default_rng(4)
    nu, times = 0.02, np.array([600.0, 1200.0, 2400.0])
    u0 = parabola(Y)
    prof = np.array([channel(Y, u0, nu, t, 0.0, H) for t in times])
    prof += rng.normal(0, 0.003, prof.shape)
    prof[0, 3] = np.nan
    fit = fit_nu(channel, Y, u0, times, prof, 0.0, H)
    assert fit["nu_num"] == pytest.approx(nu, rel=0.03)
    assert fit["n_points"] == prof.size - 1
    assert fit["rms"] == pytest.approx(0.003, rel=0.2)


def test_fit_nu_annulus_recovers_nu():
    rng = np.random.default_rng(5)
    r = np.arange(26.25, 52.0, 0.5)
    nu, times = 0.01, np.array([250.0, 1000.0, 2500.0])
    u0 = vortex(r)
    prof = np.array([annulus(r, u0, nu, t, A, B) for t in times])
    prof += rng.normal(0, 0.003, prof.shape)
    fit = fit_nu(annulus, r, u0, times, prof, A, B)
    assert fit["nu_num"] == pytest.approx(nu, rel=0.03)
    assert not fit["at_bound"]


@pytest.mark.parametrize("geometry", ["channel", "annulus"])
def test_fit_nu_zero_for_unchanged_profiles(geometry):
    if geometry == "channel":
        coord, u0, solver, args = Y, parabola(Y), channel, (0.0, H)
    else:
        coord = np.arange(26.25, 52.0, 0.5)
        u0, solver, args = vortex(coord), annulus, (A, B)
    times = np.array([100.0, 1000.0, 2400.0])
    fit = fit_nu(solver, coord, u0, times, np.tile(u0, (3, 1)), *args)
    assert fit["nu_num"] < 1e-6
    assert fit["rms"] < 1e-6
