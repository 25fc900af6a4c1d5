"""The transport-velocity formulation (sphlab.schemes.tvf) against independent references:
conservation laws, brute-force sums of the momentum equation and the background-pressure
force (the loops edac shares), Stokes' first problem, and the documented time-step bounds.

Every run here is small (a few hundred particles, a few thousand steps at most).
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.errors import UserError
from sphlab.errors import Unstable
from sphlab.run import simulate
from transport_cases import (AT_REST, CONFIGS, QUIET, box, config_state, m4_grad_brute,
                             max_speed, momentum)

CONFIG = "rayleigh_tvf.yaml"


@pytest.fixture(autouse=True)
def one_thread():
    """One numba thread, as sphlab run uses by default (and the same bits)."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


@pytest.mark.parametrize("relax, bound", [(True, 0.1), (False, None)])
def test_relaxed_channel_stays_at_rest(relax, bound):
    # Relaxed, the channel's fluid stays below 0.03 U over 300 steps (measured 0.030); from the
    # jittered lattice, unrelaxed, its density errors (2 %) give 0.39 U: 0.1 U between the two.
    scheme, st = config_state(CONFIG, AT_REST)
    if relax:
        scheme.relax(st, scheme.params.relax_steps)
        assert max_speed(st) == 0.0
    vmax = 0.0
    for _ in range(300):
        scheme.step(st)
        vmax = max(vmax, max_speed(st))
    if bound is None:
        assert vmax > 0.2, vmax
    else:
        assert vmax < bound, vmax
    assert st.scene.escaped(st) == 0


def test_relaxation_evens_the_lattice():
    # The background pressure pushes particles from crowded to sparse places: the jittered
    # lattice's density spread 2.0 % falls to 0.02 % in the relaxation (measured).
    scheme, st = config_state(CONFIG, AT_REST)
    p, nf = st.p, st.nf
    scheme.density(st, p.x, p.y)
    spread0 = np.std(p.rho[:nf]) / scheme.rho0
    scheme.relax(st, scheme.params.relax_steps)
    scheme.density(st, p.x, p.y)
    assert np.std(p.rho[:nf]) / scheme.rho0 < spread0 / 10


def test_periodic_box_conserves_linear_momentum_to_round_off():
    # With Adami's conservative stress every pair term (pressure, stress A, Morris viscosity)
    # is antisymmetric in (a, b); the background pressure moves the particles but never kicks v.
    # (The advective correction, edac's default, is not a pair force: tests/test_edac.py.)
    scheme, st = box("tvf", stress="conservative")
    m0 = momentum(st)
    e0 = float(np.sum(st.p.vx ** 2 + st.p.vy ** 2))
    for _ in range(200):
        scheme.step(st)
    scale = float(np.sum(st.p.m * np.hypot(st.p.vx, st.p.vy)))
    assert np.all(np.abs(momentum(st) - m0) < 1e-12 * scale), momentum(st) - m0
    assert abs(float(np.sum(st.p.vx ** 2 + st.p.vy ** 2)) - e0) > 0.05 * e0  # not vacuous


def _brute_momentum(st, pr, pavg, tvx, tvy, pb):
    """a and b of the transport-velocity momentum equation with numpy (Adami et al. 2013,
    Eq. 8 and 13), every pair of the periodic box."""
    p, L = st.p, 16.0
    rx, ry, gx, gy = m4_grad_brute(p.x, p.y, L)
    rho, m = p.rho, p.m
    V = m / rho
    w = V[:, None] ** 2 + V[None, :] ** 2
    pab = (rho[None, :] * pr[:, None] + rho[:, None] * pr[None, :]) \
        / (rho[:, None] + rho[None, :]) - pavg[:, None]
    dux, duy = tvx - p.vx, tvy - p.vy
    s = rho[:, None] * (dux[:, None] * gx + duy[:, None] * gy)  # rho_a (v~_a - v_a) . g
    t = rho[None, :] * (dux[None, :] * gx + duy[None, :] * gy)
    Ax = 0.5 * (p.vx[:, None] * s + p.vx[None, :] * t)
    Ay = 0.5 * (p.vy[:, None] * s + p.vy[None, :] * t)
    ax = np.sum(w * (Ax - pab * gx), axis=1) / m
    ay = np.sum(w * (Ay - pab * gy), axis=1) / m
    return ax, ay, -pb * np.sum(w * gx, axis=1) / m, -pb * np.sum(w * gy, axis=1) / m


def test_momentum_and_background_loops_match_a_brute_force_sum():
    scheme, st = box("tvf")
    p, nf = st.p, st.nf
    rng = np.random.default_rng(7)
    pr, pavg = rng.standard_normal(nf), 0.3 * rng.standard_normal(nf)
    tvx, tvy = p.vx + 0.05 * rng.standard_normal(nf), p.vy + 0.05 * rng.standard_normal(nf)
    out = [np.zeros(nf) for _ in range(4)]
    st.neighbors_at(p.x, p.y)
    lp = scheme.loops
    lp.momentum_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho, pr, pavg,
                     (p.vx, p.vy, tvx, tvy), nf, True, st.wall_prm, (True, 2.5), *out)
    for got, ref in zip(out, _brute_momentum(st, pr, pavg, tvx, tvy, 2.5)):
        assert np.max(np.abs(got - ref)) < 1e-10 * np.max(np.abs(ref)), np.max(np.abs(got - ref))


def test_advective_correction_matches_a_brute_force_sum():
    # edac's default transport correction: a_a = pressure term + sum_b V_b (v_b - v_a)
    # ((v~_a - v_a) . grad W), the difference-form gradient of v along v~ - v, against numpy.
    scheme, st = box("tvf")
    p, nf = st.p, st.nf
    rng = np.random.default_rng(8)
    pr, pavg = rng.standard_normal(nf), 0.3 * rng.standard_normal(nf)
    tvx, tvy = p.vx + 0.05 * rng.standard_normal(nf), p.vy + 0.05 * rng.standard_normal(nf)
    ax, ay = np.zeros(nf), np.zeros(nf)
    st.neighbors_at(p.x, p.y)
    scheme.loops.momentum_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho, pr,
                               pavg, (p.vx, p.vy, tvx, tvy), nf, True, st.wall_prm, (False, 0.0),
                               ax, ay, np.zeros(nf), np.zeros(nf))
    rx, ry, gx, gy = m4_grad_brute(p.x, p.y, 16.0)
    rho, m = p.rho, p.m
    V = m / rho
    w = V[:, None] ** 2 + V[None, :] ** 2
    pab = (rho[None, :] * pr[:, None] + rho[:, None] * pr[None, :]) \
        / (rho[:, None] + rho[None, :]) - pavg[:, None]
    dg = V[None, :] * ((tvx - p.vx)[:, None] * gx + (tvy - p.vy)[:, None] * gy)
    refx = -np.sum(w * pab * gx, axis=1) / m + np.sum(dg * (p.vx[None, :] - p.vx[:, None]), axis=1)
    refy = -np.sum(w * pab * gy, axis=1) / m + np.sum(dg * (p.vy[None, :] - p.vy[:, None]), axis=1)
    for got, ref in ((ax, refx), (ay, refy)):
        assert np.max(np.abs(got - ref)) < 1e-10 * np.max(np.abs(ref)), np.max(np.abs(got - ref))


def test_pressure_is_the_equation_of_state_of_the_summation_density():
    scheme, st = box("tvf")
    scheme.forces(st, at_rest=False)
    p, nf = st.p, st.nf
    ref = scheme.rho0 * scheme.c ** 2 * (p.rho[:nf] / scheme.rho0 - 1.0)
    assert np.allclose(scheme.work["pr"][:nf], ref, rtol=1e-12, atol=1e-12)
    assert np.ptp(ref) > 0  # the jittered box is not at p = 0


def test_short_rayleigh_run_recovers_nu():
    # As wcsph's (tests/test_wcsph.py): nu = 0.5, the erfc fit with the wall offset free held
    # to 10 %; a viscous operator off by a factor of 2, or walls that drag nothing, fail it.
    cfg = load_config(str(CONFIGS / CONFIG),
                      [*QUIET, "scene.length=10", "viscosity.nu=0.5", "run.t_end=50",
                       "run.sample_every=5", "scene.fit_from=10"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert abs(m["nu_eff_ratio"] - 1) < 0.1, m["nu_eff_ratio"]
    assert -1.0 < m["wall_offset"] < 0.5, m["wall_offset"]


def test_time_step_above_the_cfl_bound_is_refused_exactly_there():
    bound = 0.25 / 11  # U = 1, c = 10, h = 1
    config_state(CONFIG, [f"scheme.dt={bound * 0.999}"])
    with pytest.raises(UserError) as err:
        config_state(CONFIG, [f"scheme.dt={bound * 1.001}"])
    text = str(err.value)
    assert "scheme.dt" in text and "tvf CFL" in text and f"{bound:.4g}" in text


def test_time_step_above_the_viscous_bound_is_refused():
    with pytest.raises(UserError, match="viscous") as err:
        config_state(CONFIG, ["viscosity.nu=10"])
    assert f"{0.125 / 10:.4g}" in str(err.value)


def test_force_bound_ends_the_run_as_unstable():
    scheme, st = box("tvf", nu=5.0)
    st.p.vx *= 500
    st.p.vy *= 500
    with pytest.raises(Unstable, match="force bound"):
        scheme.step(st)
