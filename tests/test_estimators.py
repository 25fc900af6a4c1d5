"""The viscosity estimators side by side, on synthetic profiles with a known answer: each one
under its own name, ratios with excesses, flags instead of numbers for profiles that are not
diffusive, and warnings for what a run cannot measure."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import erfc

from sphlab.diagnostics.fits import momentum_flux_nu
from sphlab.monitor import MonitorParams, StabilityMonitor
from sphlab.scenes.base import RunRecord
from sphlab.scenes.rayleigh import Rayleigh, RayleighParams
from sphlab.scenes.taylor_green import TaylorGreen, TaylorGreenParams

Y = np.arange(0.5, 37.68, 1.0)
TIMES = np.arange(0.0, 251.0, 25.0)


def rayleigh_samples(nu, y0=0.0, times=TIMES, y=Y, extra=None):
    out = []
    for t in times:
        u = np.zeros_like(y) if t == 0 else erfc(np.maximum(y - y0, 0) / (2 * np.sqrt(nu * t)))
        out.append((t, y, u + (extra(y, t) if extra else 0.0)))
    return out


def diffuse(nu_of_y, y, times, dt=0.002):
    """u_t = (nu(y) u_y)_y above a plate at u = 1 (y = 0), by explicit finite volumes on a fine
    grid, sampled at the bins y: a profile whose viscosity varies across the layer."""
    fine = np.arange(0.025, y.max() + 1.0, 0.05)
    faces = np.concatenate([[0.0], 0.5 * (fine[1:] + fine[:-1])])
    k = nu_of_y(faces)
    u, t, out = np.zeros_like(fine), 0.0, []
    for target in times:
        while t < target - 1e-12:
            ghost = np.concatenate([[2.0 - u[0]], u, [u[-1]]])
            flux = np.concatenate([k, [0.0]]) * np.diff(ghost) / 0.05
            u = u + dt * np.diff(flux) / 0.05
            t += dt
        out.append((target, y, np.interp(y, fine, u)))
    return out


@pytest.mark.parametrize("y0", [0.0, -0.8, 0.4])
def test_momentum_flux_estimate_needs_no_wall_position(y0):
    s = rayleigh_samples(0.15, y0)[1:]
    fit = momentum_flux_nu(Y, [t for t, _, _ in s], [u for _, _, u in s])
    assert fit["nu"] == pytest.approx(0.15, rel=0.01)
    assert fit["nu_inner"] == pytest.approx(fit["nu_outer"], rel=0.02)


def test_momentum_flux_halves_tell_a_viscosity_that_varies_across_the_layer():
    times, y = np.arange(5.0, 41.0, 5.0), np.arange(0.5, 20.0, 1.0)
    s = diffuse(lambda f: 0.15 * (1.0 + np.exp(-f / 2.0)), y, times)  # twice nu at the wall
    fit = momentum_flux_nu(y, times, [u for _, _, u in s])
    assert fit["nu_inner"] > 1.15 * fit["nu_outer"]
    # plane by plane: the viscosity profile itself, where the layer carries a gradient
    near = fit["y_planes"] < 6.0
    exact = 0.15 * (1.0 + np.exp(-fit["y_planes"][near] / 2.0))
    np.testing.assert_allclose(fit["nu_planes"][near], exact, rtol=0.05)
    uniform = momentum_flux_nu(y, times, [u for _, _, u in diffuse(lambda f: 0.15 + 0 * f, y, times)])
    assert uniform["nu"] == pytest.approx(0.15, rel=0.03)
    assert uniform["nu_inner"] == pytest.approx(uniform["nu_outer"], rel=0.03)


def measure(samples, nu=0.15, **params):
    scene = Rayleigh(RayleighParams(**params))
    return scene.measure(RunRecord(samples, nu))


def test_every_rayleigh_estimator_reads_an_exact_profile_as_nu():
    m = measure(rayleigh_samples(0.15))
    assert m["nu_eff_ratio"] == pytest.approx(1.0, abs=0.01)
    assert m["nu_eff_ratio_fixed_offset"] == pytest.approx(1.0, abs=0.01)
    assert m["nu_flux_ratio"] == pytest.approx(1.0, abs=0.01)
    assert m["nu_delta_ratio"] == pytest.approx(1.0, abs=0.03)
    assert m["wall_offset"] == pytest.approx(0.0, abs=0.02)
    for excess in ("nu_excess", "nu_excess_fixed_offset", "nu_flux_excess", "nu_delta_excess"):
        assert abs(m[excess]) < 0.005, excess
    assert m["warnings"] == []


def test_a_deep_no_slip_plane_shows_in_the_offset_and_in_the_surface_fit():
    m = measure(rayleigh_samples(0.15, y0=-0.8))
    assert m["wall_offset"] == pytest.approx(-0.8, abs=0.05)
    assert m["nu_eff_ratio"] == pytest.approx(1.0, abs=0.02)
    assert m["nu_eff_ratio_fixed_offset"] < 0.9  # seen from the surface, the layer is thinner
    assert any("plane at the wall surface misfits" in w for w in m["warnings"])
    assert m["nu_excess_fixed_offset"] == pytest.approx(
        0.15 * (m["nu_eff_ratio_fixed_offset"] - 1))


def test_a_shear_band_is_no_viscosity_and_says_so():
    """A profile with a jump (a layer slipping over the next) fits no erfc: null, flagged."""
    band = lambda y, t: np.where(y < 4.0, 0.0, -0.08) if t > 0 else 0.0  # noqa: E731
    m = measure(rayleigh_samples(0.15, extra=band))
    assert m["fit_rms"] > 0.015
    assert m["nu_eff_ratio"] is None and m["nu_excess"] is None and m["wall_offset"] is None
    assert m["nu_eff_flag"] == "not diffusive"
    assert any("not diffusive" in w for w in m["warnings"])
    assert m["nu_flux_ratio"] is not None  # the other estimators still read what they can


def test_what_a_run_cannot_measure_is_a_warning():
    short = rayleigh_samples(0.15, times=np.array([0.0, 10.0, 20.0]))
    m = measure(short)
    assert "nu_eff_ratio" not in m
    assert "no sample at t >= scene.fit_from" in m["warnings"][0]
    thin = measure(rayleigh_samples(0.01, times=np.array([0.0, 25.0, 30.0])))
    assert thin["nu_delta_ratio"] is None
    assert any("layer is" in w and "spacings thick" in w for w in thin["warnings"])
    lid = measure(rayleigh_samples(3.0))
    assert any("reached the slip lid" in w for w in lid["warnings"])


def test_a_sample_a_hair_before_fit_from_is_in_the_window():
    times = np.array([0.0, 25.0 - 1e-12, 50.0])
    m = measure(rayleigh_samples(0.15, times=times))
    assert m["nu_eff_ratio"] == pytest.approx(1.0, abs=0.01)


def test_decoupled_needs_every_viscosity_estimate_far_below_nu():
    mon = StabilityMonitor(MonitorParams(), 1.0)
    frozen = {"nu_eff_ratio": 1e-4, "nu_delta_ratio": 5e-4, "nu_flux_ratio": None,
              "nu_eff_flag": "x"}
    assert "decoupled" in mon.decoupled(frozen)
    assert mon.decoupled({**frozen, "nu_delta_ratio": 0.9}) == ""
    assert mon.decoupled({"nu_num": 0.0}) == ""  # an inviscid flow has no ratio to judge by


def tg_samples(nu, L=50.0, times=np.arange(0.0, 251.0, 5.0), early=1.0):
    """The exact Taylor-Green profile A(t) sin(k y), its amplitude scaled by ``early`` from
    t = 5 on (an early loss of 1 - early)."""
    k = 2 * np.pi / L
    y = np.arange(0.5, L, 1.0)
    b = 8 * np.pi ** 2 * nu / L ** 2
    return [(t, y, (1.0 if t < 5 else early) * np.exp(-b * t) * np.sin(k * y)) for t in times]


def test_taylor_green_decay_rate_reads_nu_and_the_early_loss():
    scene = TaylorGreen(TaylorGreenParams())
    m = scene.measure(RunRecord(tg_samples(0.5), 0.5))
    assert m["nu_eff_ratio"] == pytest.approx(1.0, rel=1e-6)
    assert m["amplitude_loss_early"] == pytest.approx(0.0, abs=1e-9)
    lossy = scene.measure(RunRecord(tg_samples(0.5, early=0.7), 0.5))
    assert lossy["amplitude_loss_early"] == pytest.approx(0.3, rel=1e-6)
    assert lossy["amplitude_intercept"] == pytest.approx(0.7, rel=1e-6)
    assert lossy["nu_eff_ratio"] == pytest.approx(1.0, rel=1e-6)  # the rate is unchanged


def test_taylor_green_early_loss_between_samples():
    """Samples every 4.995 (a dt of 0.015 and 333 steps) never land on t = L/U = 50: the loss
    is read between the samples around it, and is the same as with a sample on it."""
    scene = TaylorGreen(TaylorGreenParams())
    times = np.arange(0.0, 251.0, 4.995)
    lossy = scene.measure(RunRecord(tg_samples(0.5, times=times, early=0.7), 0.5))
    assert lossy["amplitude_loss_early"] == pytest.approx(0.3, rel=1e-6)
    assert not any("amplitude_loss_early" in w for w in lossy["warnings"])
    short = scene.measure(RunRecord(tg_samples(0.5, times=np.arange(0.0, 40.0, 4.995)), 0.5))
    assert "amplitude_loss_early" not in short
    assert any("no amplitude_loss_early" in w for w in short["warnings"])


def test_taylor_green_amplitude_of_the_initial_field():
    from sphlab.registry import registry
    scene = TaylorGreen(TaylorGreenParams(length=20.0, jitter=0.0, start="lattice"))
    p, nf, _ = scene.build(registry("kernel").get("m4")(), np.random.default_rng(0))
    scene.initial_velocity(p, nf)

    class St:  # the profile reads the particles only
        pass
    st = St()
    st.p, st.nf = p, nf
    y, u = scene.profile(st)
    assert scene.amplitude(y, u) == pytest.approx(1.0, rel=1e-9)


def test_annulus_warns_when_the_profile_gains_or_loses_angular_momentum():
    """1-D diffusion conserves int u r^2 dr: exactly diffused profiles raise no warning; a
    profile that also lost 3 % of its angular momentum (a torque) does, and nu_num stays."""
    from sphlab.diagnostics.diffusion import annulus as diffuse_annulus
    from sphlab.scenes.annulus import Annulus, AnnulusParams

    scene = Annulus(AnnulusParams())
    r = np.arange(26.5, 40.0, 1.0)
    u0 = 26.0 / r
    times = np.arange(0.0, 1001.0, 100.0)
    exact = [(t, r, diffuse_annulus(r, u0, 0.01, t, 26.0, 40.0)) for t in times]
    m = scene.measure(RunRecord(exact, 0.0))
    assert abs(m["profile_angular_momentum_drift"]) < 1e-3
    assert m["warnings"] == []
    assert m["nu_num"] == pytest.approx(0.01, rel=0.05)
    torqued = [(t, r, u * (1 - 0.03 * t / 1000.0)) for t, r, u in exact]
    m = scene.measure(RunRecord(torqued, 0.0))
    assert m["profile_angular_momentum_drift"] == pytest.approx(-0.03, abs=2e-3)
    assert "absorbs a torque" in m["warnings"][0]


def test_a_noisy_channel_profile_gives_no_numerical_viscosity():
    from sphlab.diagnostics.diffusion import channel
    from sphlab.scenes.parabolic_channel import ParabolicChannel, ParabolicParams

    scene = ParabolicChannel(ParabolicParams())
    y = np.arange(0.5, 37.68, 0.99)
    u0 = scene.u0(y)
    rng = np.random.default_rng(0)
    times = np.arange(0.0, 2401.0, 240.0)
    clean = [(t, y, channel(y, u0, 0.05, t, 0.0, 37.68)) for t in times]
    m = scene.measure(RunRecord(clean, 0.0))
    assert m["nu_num"] == pytest.approx(0.05, rel=0.02) and "nu_num_flag" not in m
    noisy = [(t, y, u + (rng.normal(0, 0.08, y.size) if t > 0 else 0)) for t, y, u in clean]
    m = scene.measure(RunRecord(noisy, 0.0))
    assert m["nu_num"] is None and m["nu_num_flag"] == "not diffusive"
    assert any("not diffusive" in w for w in m["warnings"])
