"""The EDAC scheme (sphlab.schemes.edac) against independent references: conservation laws, a
brute-force sum of its pressure equation, Stokes' first problem, the Taylor-Green vortex's
exact decay and pressure, and the documented time-step bounds.

Every run here is small (a few hundred particles, a few thousand steps at most).
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.errors import UserError
from sphlab.errors import Unstable
from sphlab.particles import Particles
from sphlab.run import simulate
from sphlab.space import Domain
from transport_cases import (AT_REST, CONFIGS, QUIET, PeriodicBox, box, config_state,
                             m4_grad_brute, max_speed, momentum)

CONFIG = "rayleigh_edac.yaml"


@pytest.fixture(autouse=True)
def one_thread():
    """One numba thread, as sphlab run uses by default (and the same bits)."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


def test_rest_stays_exactly_at_rest_while_the_background_pressure_evens_the_lattice():
    # At rest div v = 0 keeps p = 0 and A = 0, so v = 0 is an exact fixed point of EDAC; the
    # particles still move, with the transport velocity, from crowded to sparse places: the
    # relaxation takes the jittered lattice's density spread from 2.0 % to 0.44 % (measured at its end).
    scheme, st = config_state(CONFIG, AT_REST)
    p, nf = st.p, st.nf
    scheme.density(st, p.x, p.y)
    spread0 = np.std(p.rho[:nf]) / scheme.rho0
    x0 = p.x.copy()
    scheme.relax(st, scheme.params.relax_steps)
    for _ in range(100):
        scheme.step(st)
    assert max_speed(st) == 0.0 and np.all(scheme.pressure[:nf] == 0.0)
    assert np.max(np.abs(p.x - x0)) > 0.05  # the particles did move
    scheme.density(st, p.x, p.y)
    assert np.std(p.rho[:nf]) / scheme.rho0 < spread0 / 3, (spread0, np.std(p.rho[:nf]))
    assert st.scene.escaped(st) == 0


@pytest.mark.parametrize("relax, bound", [(True, 0.025), (False, None)])
def test_plug_flow_along_slip_walls_stays_uniform(relax, bound):
    # The exact solution of a uniform flow between normal-only (slip) walls is that nothing
    # changes. With Adami's conservative stress, relaxed, the velocity departs from U by at
    # most 0.016 U in 300 steps (measured); from the jittered lattice, unrelaxed, by 0.040 U:
    # 0.025 U lies between the two. (The default advective correction keeps it exactly: the
    # test after this one.)
    scheme, st = config_state(CONFIG, [*AT_REST, "scheme.stress=conservative"])
    p, nf = st.p, st.nf
    if relax:
        scheme.relax(st, scheme.params.relax_steps)
    st.scene.initial_velocity(p, nf)
    u0 = p.vx[:nf].copy()
    assert np.all(u0 == 1.0)
    dev = 0.0
    for _ in range(300):
        scheme.step(st)
        dev = max(dev, float(np.max(np.hypot(p.vx[:nf] - u0, p.vy[:nf]))))
    if bound is None:
        assert dev > 0.03, dev
    else:
        assert dev < bound, dev


def test_plug_flow_along_slip_walls_is_an_exact_solution_with_the_advective_correction():
    # A uniform flow between slip walls is an exact solution of the Euler equations whatever
    # the particles' arrangement. With the advective correction ((v~ - v) . grad) v it is one
    # of the scheme too: div v, grad v and so dp/dt and a vanish identically while the
    # background pressure rearranges the lattice. Adami's conservative stress adds
    # U div(rho (v~ - v)) / rho, which depends on U itself: the same flow departs from U
    # (measured 0.016 U in 300 steps; the near-wall drag that made the paper's channels
    # unstable, docs/results.md).
    dev = {}
    for form in ("advective", "conservative"):
        scheme, st = config_state(CONFIG, [*AT_REST, f"scheme.stress={form}"])
        p, nf = st.p, st.nf
        scheme.relax(st, scheme.params.relax_steps)
        st.scene.initial_velocity(p, nf)
        x0 = p.x[:nf].copy()
        dev[form] = 0.0
        for _ in range(300):
            scheme.step(st)
            dev[form] = max(dev[form], float(np.max(np.hypot(p.vx[:nf] - 1.0, p.vy[:nf]))))
        moved = np.max(np.abs((p.x[:nf] - x0 - 300 * scheme.dt + 5.0) % 10.0 - 5.0))
        assert moved > 1e-3, moved  # the transport velocity did rearrange the particles
    assert dev["advective"] < 1e-12, dev
    assert dev["conservative"] > 1e-3, dev


def test_advective_correction_is_galilean_invariant():
    # Adding a uniform velocity U to every particle (and to v~) leaves the exact momentum
    # equation unchanged. The advective correction's accelerations change by round-off only;
    # the conservative stress's by U div(rho (v~ - v)) / rho, here a sizeable fraction.
    scheme, st = box("edac", average_pressure=False)
    p, nf = st.p, st.nf
    rng = np.random.default_rng(11)
    pr = rng.standard_normal(nf)
    dvx, dvy = 0.05 * rng.standard_normal(nf), 0.05 * rng.standard_normal(nf)
    st.neighbors_at(p.x, p.y)
    zero = np.zeros(nf)

    def accel(conservative, U):
        vx, vy = p.vx + U, p.vy.copy()
        ax, ay = np.zeros(nf), np.zeros(nf)
        scheme.loops.momentum_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho,
                                   pr, zero, (vx, vy, vx + dvx, vy + dvy), nf, True,
                                   st.wall_prm, (conservative, 0.0), ax, ay, zero.copy(),
                                   zero.copy())
        return ax, ay

    for conservative in (False, True):
        ax0, ay0 = accel(conservative, 0.0)
        ax1, ay1 = accel(conservative, 3.0)
        change = np.max(np.hypot(ax1 - ax0, ay1 - ay0)) / np.max(np.hypot(ax0, ay0))
        if conservative:
            assert change > 0.1, change
        else:
            assert change < 1e-12, change


def test_periodic_box_conserves_linear_momentum_to_round_off():
    # Without the average-pressure subtraction and with Adami's conservative stress every pair
    # term (pressure, stress A, Morris viscosity) is antisymmetric in (a, b): momentum changes
    # only by round-off.
    scheme, st = box("edac", average_pressure=False, stress="conservative")
    m0 = momentum(st)
    e0 = float(np.sum(st.p.vx ** 2 + st.p.vy ** 2))
    for _ in range(200):
        scheme.step(st)
    scale = float(np.sum(st.p.m * np.hypot(st.p.vx, st.p.vy)))
    assert np.all(np.abs(momentum(st) - m0) < 1e-12 * scale), momentum(st) - m0
    assert abs(float(np.sum(st.p.vx ** 2 + st.p.vy ** 2)) - e0) > 0.05 * e0  # not vacuous


def test_average_pressure_breaks_exact_momentum_conservation():
    # The paper's subtraction of each particle's mean pressure is one-sided (pavg_a is not
    # pavg_b), so momentum is not conserved: in this jittered box with random velocities it
    # drifts by 0.9 % of sum m |v| in 200 steps (measured; in the Taylor-Green vortex 7e-4).
    # The conserving form is the test above; this one shows that the switch switches.
    scheme, st = box("edac", average_pressure=True, stress="conservative")
    m0 = momentum(st)
    for _ in range(200):
        scheme.step(st)
    scale = float(np.sum(st.p.m * np.hypot(st.p.vx, st.p.vy)))
    drift = np.max(np.abs(momentum(st) - m0)) / scale
    assert drift > 1e-6, drift


def test_pressure_equation_matches_a_brute_force_sum():
    # dp_a/dt = rho_a c^2 sum_b (m_b/rho_b) v_ab . grad W + nu_e / m_a sum_b (V_a^2 + V_b^2)
    # 2 rho_a rho_b / (rho_a + rho_b) (p_a - p_b) r . grad W / (r^2 + eps), against numpy.
    scheme, st = box("edac")
    p, nf, w = st.p, st.nf, scheme.work
    rng = np.random.default_rng(5)
    w["pr"][:] = rng.standard_normal(nf)
    dp = np.zeros(nf)
    c2, nu_e, eps = scheme.c ** 2, scheme.nu_e, 0.01
    st.neighbors_at(p.x, p.y)
    scheme.loops.edac_pressure_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho,
                                    w["pr"], p.vx, p.vy, nf, (c2, nu_e, eps), True, st.wall_prm,
                                    dp)
    rx, ry, gx, gy = m4_grad_brute(p.x, p.y, 16.0)
    rho, m, pr = p.rho, p.m, w["pr"]
    V = m / rho
    div = ((p.vx[:, None] - p.vx[None, :]) * gx + (p.vy[:, None] - p.vy[None, :]) * gy)
    ref = rho * c2 * np.sum(V[None, :] * div, axis=1)
    eta = 2 * rho[:, None] * rho[None, :] / (rho[:, None] + rho[None, :])
    lap = ((V[:, None] ** 2 + V[None, :] ** 2) * eta * (pr[:, None] - pr[None, :])
           * (rx * gx + ry * gy) / (rx * rx + ry * ry + eps))
    ref += nu_e / m * lap.sum(axis=1)
    assert np.max(np.abs(dp - ref)) < 1e-10 * np.max(np.abs(ref)), np.max(np.abs(dp - ref))


def test_pressure_diffusion_smooths_a_pressure_peak():
    # At rest the EDAC equation is a diffusion of p: a single peak spreads, its maximum falls
    # and the total (sum V p) is conserved by the antisymmetric exchange.
    scheme, st = box("edac", alpha=2.0)
    st.p.vx[:] = 0.0
    st.p.vy[:] = 0.0
    pr = scheme.work["pr"]
    pr[:] = 0.0
    pr[100] = 1.0
    vol = st.p.m / st.p.rho
    total = float(np.sum(vol * pr[: st.nf]))
    scheme._drift(st, 0.02)
    assert pr[100] < 1.0 and np.sum(pr[: st.nf] > 0) > 5
    assert abs(float(np.sum(vol * pr[: st.nf])) - total) < 0.05 * total


@pytest.mark.parametrize("centripetal", [False, True])
def test_wall_pressure_carries_the_free_vortex_radial_gradient(centripetal):
    # The free vortex u = C / r between the annulus's walls at rest has p = -rho C^2 / (2 r^2):
    # dp/dn = rho kappa u^2 at each wall. With the fluid's exact velocity and pressure, the
    # walls' extrapolated pressure (Adami et al. 2012 Eq. 27 with the fluid's acceleration)
    # matches the exact field at the first wall rows to second order, where Shepard's zero
    # gradient misses it by rho u^2 / r times the rows' distance. With the scene's centripetal
    # predictor term the flow's acceleration is supplied as a body force (g = a), dp/dn = 0 is
    # the consistent condition, and the extrapolation is Shepard's.
    scheme, st = config_state("annulus.yaml", ["scheme.name=edac", "scheme.dt=0.02", "scene.jitter=0",
                                               f"scene.centripetal={str(centripetal).lower()}"])
    p, nf, w = st.p, st.nf, scheme.work
    st.scene.initial_velocity(p, nf)
    C, rho0 = st.scene.params.circulation, scheme.rho0
    r = np.hypot(p.x, p.y)
    exact = -rho0 * C * C / (2 * r * r)
    scheme.density(st, p.x, p.y)
    w["pr"][:nf] = exact[:nf]
    scheme._pressure(st, at_rest=False)
    shepard = w["pr"].copy()
    zero = np.zeros(nf)
    scheme.loops.wall_pressure_pass(st.kern, st.nl.rows, p.x, p.y, st.period, p.rho,
                                    (p.vx, p.vy, zero, zero), (p.nx, p.ny, 0 * p.curv),
                                    w["pr"], nf, len(p), shepard)
    prm = st.scene.params
    first = (np.arange(len(p)) >= nf) & ((np.abs(r - prm.r_in) < 1) | (np.abs(r - prm.r_out) < 1))
    err = np.max(np.abs(w["pr"][first] - exact[first]))
    err_shepard = np.max(np.abs(shepard[first] - exact[first]))
    if centripetal:
        assert np.max(np.abs(w["pr"][first] - shepard[first])) < 1e-6 * err_shepard
    else:
        assert err_shepard > 0.02, err_shepard  # rho u^2 / r ~ 0.04 at the inner wall
        assert err < 0.1 * err_shepard, (err, err_shepard)


def test_short_rayleigh_run_recovers_nu():
    # nu = 0.5 is well above the scheme's numerical viscosity at h = dx; the erfc fit with the
    # wall offset free is held to 10 %, as wcsph's (tests/test_wcsph.py): a viscous operator
    # off by a factor of 2, or walls that drag nothing, fail it.
    cfg = load_config(str(CONFIGS / CONFIG),
                      [*QUIET, "scene.length=10", "viscosity.nu=0.5", "run.t_end=50",
                       "run.sample_every=5", "scene.fit_from=10"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert abs(m["nu_eff_ratio"] - 1) < 0.1, m["nu_eff_ratio"]
    assert -1.0 < m["wall_offset"] < 0.5, m["wall_offset"]


def test_taylor_green_decays_at_the_exact_rate_from_the_exact_pressure():
    # A 20 x 20 box at Re = U L / nu = 100 (nu = 0.2), three eddy turnovers, from the square
    # lattice (edac's relaxation does not settle a glass: density error 0.025 after 400
    # steps): the amplitude decays at the exact rate 8 pi^2 nu / L^2 within 10 % and loses
    # under 5 % in the first turnover beyond its own fitted decay, from the exact pressure and
    # from the equilibrium one. Against the fitted rate (sphlab 0.8.0) the exact pressure no
    # longer loses less than the equilibrium (measured 0.032 against 0.022; against the exact
    # rate, 0.7.0's definition, it was 0.006 against 0.013): the acoustic start-up of the
    # equilibrium start shows in the fitted rate, not in the early loss.
    over = [*QUIET, "scene.length=20", "viscosity.nu=0.2", "run.t_end=60", "run.sample_every=2",
            "scene.start=lattice"]
    runs = {ip: simulate(load_config(str(CONFIGS / "taylor_green_edac.yaml"),
                                     [*over, f"scheme.initial_pressure={ip}"])).metrics
            for ip in ("scene", "equilibrium")}
    for ip, m in runs.items():
        assert m["status"] == "ok", m["status_reason"]
        assert m["initial_pressure"] == ip
        assert abs(m["nu_eff_ratio"] - 1) < 0.1, m["nu_eff_ratio"]
        assert abs(m["amplitude_loss_early"]) < 0.05, m["amplitude_loss_early"]


def test_the_scene_pressure_enters_at_the_first_step_after_the_relaxation():
    scheme, st = config_state("taylor_green_edac.yaml", ["scene.length=12", "viscosity.nu=0.12"])
    scheme.relax(st, 20)
    relaxed = scheme.pressure[: st.nf].copy()
    exact = st.scene.initial_pressure(st.p, st.nf, scheme.rho0)
    assert np.ptp(exact) > 0.5 * scheme.rho0  # the field is there: -rho0 U^2 / 2 ... rho0 U^2 / 2
    st.scene.initial_velocity(st.p, st.nf)
    scheme.relax(st, 0)  # a relaxation (run.py relaxes in three calls) does not add it
    assert np.array_equal(scheme.pressure[: st.nf], relaxed)
    scheme._start(st)
    assert np.allclose(scheme.pressure[: st.nf], relaxed + exact, rtol=0, atol=1e-12)


def test_time_step_above_the_cfl_bound_is_refused_exactly_there():
    bound = 0.25 / 11  # U = 1, c = 10, h = 1
    config_state(CONFIG, [f"scheme.dt={bound * 0.999}"])
    with pytest.raises(UserError) as err:
        config_state(CONFIG, [f"scheme.dt={bound * 1.001}"])
    text = str(err.value)
    assert "scheme.dt" in text and "edac CFL" in text and f"{bound:.4g}" in text


def test_time_step_above_the_viscous_bound_is_refused():
    with pytest.raises(UserError, match="viscous") as err:
        config_state(CONFIG, ["viscosity.nu=10"])  # 0.125 h^2 / nu = 0.0125 < dt = 0.02
    assert f"{0.125 / 10:.4g}" in str(err.value)


def test_time_step_above_the_pressure_diffusion_bound_is_refused():
    # nu_e = alpha h c / 8 = 12.5 at alpha = 10: 0.125 h^2 / nu_e = 0.01 < dt = 0.02
    with pytest.raises(UserError, match="edac edac") as err:
        config_state(CONFIG, ["scheme.alpha=10"])
    assert "scheme.dt" in str(err.value) and "0.01" in str(err.value)
    config_state(CONFIG, ["scheme.alpha=10", "scheme.dt=0.0099"])  # below it: accepted


def test_force_bound_ends_the_run_as_unstable():
    scheme, st = box("edac", nu=5.0)
    st.p.vx *= 500
    st.p.vy *= 500
    with pytest.raises(Unstable, match="force bound"):
        scheme.step(st)


class AcousticBox(PeriodicBox):
    """A doubly periodic square lattice (n x 8, no jitter) carrying one small standing sound
    wave, v_x = eps sin(k x), p = 0: k = 2 pi / n."""

    name = "edac_acoustic_box_test"
    n = 32
    eps = 1e-3

    def build(self, kernel, rng):
        nx, ny = self.n, 8
        X, Y = np.meshgrid(np.arange(nx) + 0.5, np.arange(ny) + 0.5, indexing="ij")
        p = Particles.allocate(nx * ny)
        p.x[:], p.y[:] = X.ravel(), Y.ravel()
        p.vx[:] = self.eps * np.sin(2 * np.pi * p.x / nx)
        return p, nx * ny, Domain((0.0, 0.0), (float(nx), float(ny)), (True, True))


def acoustic_decay_rate(alpha: float) -> tuple[float, float, float]:
    """The decay rate of the wave's energy over t = 50 (15 periods): measured, linear theory,
    and the theory's at alpha = 0.5 (a scale for alpha = 0)."""
    scheme, st = box("edac", nu=0.0, alpha=alpha, scene=AcousticBox())
    p, nf, n = st.p, st.nf, AcousticBox.n
    k = 2 * np.pi / n
    s, c = np.sin(k * p.x[:nf]), np.cos(k * p.x[:nf])
    times, energy = [], []
    for step in range(2501):
        if step % 10 == 0:  # the mode's amplitudes: A_v sin(kx), A_p cos(kx)
            av = 2 * np.mean(p.vx[:nf] * s)
            ap = 2 * np.mean(scheme.pressure[:nf] * c) / (scheme.rho0 * scheme.c)
            times.append(st.t)
            energy.append(av * av + ap * ap)
        scheme.step(st)
        st.t = (step + 1) * scheme.dt
    slope = np.polyfit(times, np.log(energy), 1)[0]
    # the paper's nu_e = alpha h c / 8 (Ramachandran & Puri 2019, Eq. 18), not the scheme's own
    h, c = st.kernel.axes()[0], scheme.c
    return -slope, alpha * h * c / 8 * k * k, 0.5 * h * c / 8 * k * k


@pytest.mark.parametrize("alpha", [0.0, 0.5, 2.0])
def test_sound_wave_decays_at_the_rate_of_the_pressure_diffusion(alpha):
    # Linearised, EDAC is dv/dt = -grad p / rho, dp/dt = -rho c^2 div v + nu_e lap p: a sound
    # wave of wavenumber k has s^2 + nu_e k^2 s + c^2 k^2 = 0, so its energy (rho v^2 + p^2 /
    # (rho c^2)) / 2 decays at nu_e k^2 on average over its periods, with nu_e = alpha h c / 8.
    # alpha sets how fast a domain's slowest waves die (the inviscid parabolic channel needs
    # alpha >= 1: docs/results.md). Measured: 1.0008 (alpha = 0.5) and 1.0016 (2) of the
    # rate, and without damping (alpha = 0) the wave keeps its energy to 1e-8 per unit time;
    # the 2 % bounds the SPH Laplacian's error on the lattice (k h = 0.2, the 0.01 h^2
    # regulariser) and the fit's.
    measured, theory, half = acoustic_decay_rate(alpha)
    assert abs(measured - theory) < 0.02 * max(theory, half), (measured, theory)


def rayleigh_small(background: float) -> dict:
    """A small Rayleigh flow (10 x 20 spacings, the config's nu = 0.15, t = 75) at the given
    background pressure: its metrics."""
    cfg = load_config(str(CONFIGS / CONFIG),
                      [*QUIET, "scene.length=10", "scene.height=20", "run.t_end=75",
                       "run.sample_every=12.5", f"scheme.background={background}"])
    return simulate(cfg).metrics


def test_rayleigh_flux_falls_under_the_operator_moment_with_the_papers_background_pressure():
    # Stokes' first problem: u = U erfc(y / 2 sqrt(nu t)), and the momentum above any plane in
    # the fluid changes only by the viscous flux through it (the flux estimator, which needs no
    # wall position). A scheme that adds no viscosity of its own reads the viscous operator's
    # second moment on its particles (operator_moment). At p_b = rho0 c^2 (the paper's, the
    # default) the push rearranges the layer's rows and the flux reads several % under the
    # moment (issue 25, finding 6: 0.947 / 0.984 on the full flow); at 0.5 rho0 c^2 within
    # 1.5 % (0.974 / 0.986), which the parabolic channel's density drift does not allow as a
    # default (sphlab/schemes/edac.py).
    weak, paper = rayleigh_small(0.5), rayleigh_small(1.0)
    for m in (weak, paper):
        assert m["status"] == "ok", m["status_reason"]
    assert abs(weak["nu_flux_ratio"] / weak["operator_moment"] - 1) < 0.015, weak
    assert paper["nu_flux_ratio"] / paper["operator_moment"] < weak["nu_flux_ratio"] / weak["operator_moment"] - 0.01


@pytest.mark.parametrize("divergence", ["momentum", "transport"])
def test_pressure_follows_the_summation_density_with_the_transport_divergence(divergence):
    # The particles move with v~, so the summation density obeys drho_a/dt = sum_b m_b
    # v~_ab . grad W exactly. With divergence: transport (and no pressure diffusion, alpha = 0)
    # EDAC's dp/dt = rho_a c^2 sum_b V_b v~_ab . grad W is c^2 times that rate to O(delta rho):
    # p tracks c^2 (rho - rho(0)). From rest, the background pressure alone rearranges the
    # jittered box (by 6 % of rho in 10 steps); measured: the means agree to 0.1 %, the
    # particles correlate at 0.98 (the O(delta rho) factor rho_a / rho_b and the midpoint rule
    # part them as the steps add up). With the paper's div v the pressure never sees it (v
    # stays exactly 0, so p stays exactly 0): the summation density is free to drift, nothing
    # restores it (the density drift of edac's long runs, issue 25).
    scheme, st = box("edac", alpha=0.0, divergence=divergence)
    p, nf = st.p, st.nf
    p.vx[:] = 0.0
    p.vy[:] = 0.0
    scheme.density(st, p.x, p.y)
    rho0 = p.rho[:nf].copy()
    for _ in range(10):
        scheme.step(st)
    scheme.density(st, p.x, p.y)
    drho = p.rho[:nf] - rho0
    dp = scheme.pressure[:nf] / scheme.c ** 2
    assert np.max(np.abs(drho)) > 1e-2  # the background pressure did move the particles
    if divergence == "momentum":
        assert np.all(dp == 0.0) and max_speed(st) == 0.0
    else:
        assert abs(np.mean(dp) - np.mean(drho)) < 0.02 * abs(np.mean(drho)), (dp.mean(), drho.mean())
        assert np.corrcoef(dp, drho)[0, 1] > 0.95
