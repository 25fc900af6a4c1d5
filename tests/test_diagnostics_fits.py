"""Rayleigh-flow fits against synthetic erfc profiles with known nu and wall offset."""

import numpy as np
import pytest
from scipy.special import erfc, erfcinv

from sphlab.diagnostics.fits import delta_thickness, fit_erfc, nu_from_delta

Y = np.arange(0.25, 37.5, 0.5)
TIMES = np.array([50.0, 100.0, 175.0, 250.0])


def synthetic(nu, y0, noise, seed=0):
    rng = np.random.default_rng(seed)
    z = np.maximum(Y - y0, 0.0)[None, :] / (2 * np.sqrt(nu * TIMES[:, None]))
    return erfc(z) + rng.normal(0, noise, (TIMES.size, Y.size))


def test_fit_erfc_recovers_nu_and_offset_with_noise():
    nu, y0 = 0.225, 0.4
    prof = synthetic(nu, y0, 0.01)
    prof[1, 5] = np.nan  # empty bins are skipped
    fit = fit_erfc(Y, TIMES, prof, U=1.0)
    assert fit["nu_eff"] == pytest.approx(nu, rel=0.03)
    assert fit["wall_offset"] == pytest.approx(y0, abs=0.1)
    assert fit["n_points"] == TIMES.size * Y.size - 1
    assert fit["rms"] == pytest.approx(0.01, rel=0.2)


def test_fit_erfc_fixed_offset():
    nu, y0 = 0.15, 0.5
    prof = synthetic(nu, y0, 0.003, seed=3)
    fit = fit_erfc(Y, TIMES, prof, U=1.0, wall_offset=y0)
    assert fit["wall_offset"] == y0
    assert fit["nu_eff"] == pytest.approx(nu, rel=0.01)
    # Holding the offset at the wrong place biases nu: the fit must actually use it.
    wrong = fit_erfc(Y, TIMES, prof, U=1.0, wall_offset=-1.5)
    assert wrong["nu_eff"] > 1.1 * nu


def test_fit_erfc_scales_with_U_and_skips_t0():
    nu = 0.3
    prof = 2.0 * synthetic(nu, 0.0, 0.0)
    times = TIMES.copy()
    prof = np.vstack([np.zeros(Y.size), prof])  # t = 0 row: no information, must be skipped
    times = np.concatenate([[0.0], times])
    fit = fit_erfc(Y, times, prof, U=2.0, wall_offset=0.0)
    assert fit["nu_eff"] == pytest.approx(nu, rel=1e-6)
    assert fit["n_points"] == TIMES.size * Y.size


@pytest.mark.parametrize("t", [60.0, 110.0, 170.0, 250.0])
def test_delta_thickness_on_analytic_profile(t):
    nu = 0.15
    u = erfc(Y / (2 * np.sqrt(nu * t)))
    exact = 2 * erfcinv(0.01) * np.sqrt(nu * t)
    # Linear interpolation over a 0.5-wide bin of a convex tail: error well below 0.05;
    # taking the nearest bin centre instead would be off by up to 0.25.
    assert delta_thickness(Y, u, 1.0) == pytest.approx(exact, abs=0.03)
    assert nu_from_delta(delta_thickness(Y, u, 1.0), t) == pytest.approx(nu, rel=0.005)


def test_delta_thickness_first_crossing_and_never():
    y = np.arange(10.0)
    u = np.array([1.0, 0.5, 0.1, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0])
    assert delta_thickness(y, u, 1.0, frac=0.05) == pytest.approx(2.0 + 0.05 / 0.1)
    assert np.isnan(delta_thickness(y, np.ones(10), 1.0))
    # NaN bins are skipped; order of the input does not matter.
    u2 = u.copy()
    u2[2] = np.nan
    assert delta_thickness(y[::-1], u2[::-1], 1.0, frac=0.05) == pytest.approx(1.0 + 2 * 0.45 / 0.5)


def test_nu_from_delta_inverts_and_constant():
    assert 2 * erfcinv(0.01) == pytest.approx(3.6428, abs=1e-4)
    nu, t = 0.15, 250.0
    delta = 3.642773 * np.sqrt(nu * t)
    assert nu_from_delta(delta, t) == pytest.approx(nu, rel=1e-5)
    arr = nu_from_delta(np.array([delta, 2 * delta]), np.array([t, t]))
    assert np.allclose(arr, [nu, 4 * nu], rtol=1e-5)
