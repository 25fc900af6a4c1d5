"""The weakly compressible SPH baseline (sphlab.schemes.wcsph) against independent references:
conservation laws, finite differences, brute-force sums, Stokes' first problem, and the
documented time-step bound.

Every run here is small (a few hundred particles, a few thousand steps at most).
"""

from __future__ import annotations

import math
from pathlib import Path

import numba
import numpy as np
import pytest

from sphlab import cli
from sphlab.config import load_config
from sphlab.errors import UserError
from sphlab.errors import Unstable
from sphlab.particles import Particles
from sphlab.registry import registry
from sphlab.run import assemble, simulate
from sphlab.scenes.base import Scene
from sphlab.space import Domain
from sphlab.state import State

CONFIG = str(Path(__file__).resolve().parents[1] / "configs" / "rayleigh_wcsph.yaml")
QUIET = ["run.snapshots=0", "run.figures=false"]
# A channel at rest: the Rayleigh config's scheme, kernel and walls, but a scene whose walls
# never move, and no viscosity (nothing to diffuse).
AT_REST = ["scene.name=uniform_channel", "scene.length=10", "viscosity.name=none",
           "viscosity.nu=0"]


@pytest.fixture(autouse=True)
def one_thread():
    """One numba thread, as sphlab run uses by default: on a busy machine the thread pool's
    waits make these small runs many times slower, and one thread gives the same bits."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


def _state(overrides=()):
    cfg = load_config(CONFIG, [*QUIET, *overrides])
    plugins = assemble(cfg)
    st = State.from_plugins(plugins, rng=np.random.default_rng(cfg.seed))
    plugins["scheme"].prepare(st)
    return plugins["scheme"], st


class PeriodicBox(Scene):
    """A doubly periodic box of jittered fluid with random velocities and no walls."""

    name = "wcsph_periodic_box_test"
    n = 16

    def build(self, kernel, rng):
        n = self.n
        g = np.arange(n) + 0.5
        X, Y = np.meshgrid(g, g, indexing="ij")
        p = Particles.allocate(n * n)
        p.x[:] = (X.ravel() + rng.uniform(-0.2, 0.2, n * n)) % n
        p.y[:] = (Y.ravel() + rng.uniform(-0.2, 0.2, n * n)) % n
        p.vx[:] = rng.normal(0, 0.1, n * n)
        p.vy[:] = rng.normal(0, 0.1, n * n)
        return p, n * n, Domain((0.0, 0.0), (float(n), float(n)), (True, True))


def _box(nu=0.1, **scheme_params):
    kernel = registry("kernel").get("m4")()
    visc_cls = registry("viscosity").get("morris")
    scene = PeriodicBox()
    cls = registry("scheme").get("wcsph")
    scheme = cls(cls.Params(**scheme_params))
    st = State.from_plugins(dict(scene=scene, kernel=kernel, viscosity=visc_cls(visc_cls.Params(nu=nu)),
                                 wall_model=registry("wall_model").get("normal_only")(),
                                 orientation=registry("orientation").get("fixed")(), scheme=scheme),
                            rng=np.random.default_rng(3))
    scheme.prepare(st)
    return scheme, st


def _momentum(st):
    p, nf = st.p, st.nf
    return np.array([np.sum(p.m[:nf] * p.vx[:nf]), np.sum(p.m[:nf] * p.vy[:nf])])


@pytest.mark.parametrize("mode", [["scheme.density=continuity"],
                                  ["scheme.density=summation", "scheme.delta=0"]])
def test_relaxed_channel_stays_at_rest(mode):
    # Without the relaxation the jittered lattice's density errors (5 %) send acoustic noise
    # of 0.03-0.1 U through the channel over these 300 steps; relaxed, it stays near 0.007 U
    # (the residual of the disordered packing's slow creep). 0.02 U lies between the two.
    scheme, st = _state([*AT_REST, *mode])
    scheme.relax(st, scheme.params.relax_steps)
    p, nf = st.p, st.nf
    assert np.all(p.vx[:nf] == 0) and np.all(p.vy[:nf] == 0)
    vmax = 0.0
    for _ in range(300):
        scheme.step(st)
        vmax = max(vmax, float(np.sqrt(np.max(p.vx[:nf] ** 2 + p.vy[:nf] ** 2))))
    assert vmax < 0.02, vmax
    assert st.scene.escaped(st) == 0


@pytest.mark.parametrize("params", [dict(density="continuity", delta=0.1),
                                    dict(density="summation", delta=0.0, eos="linear")])
def test_periodic_box_conserves_linear_momentum_to_round_off(params):
    # Every pair term (pressure, Morris viscosity) is antisymmetric in (a, b), and the KDK
    # kicks by the mean of two such sums: momentum changes only by round-off.
    scheme, st = _box(**params)
    m0 = _momentum(st)
    e0 = float(np.sum(st.p.vx ** 2 + st.p.vy ** 2))
    for _ in range(200):
        scheme.step(st)
    scale = float(np.sum(st.p.m * np.hypot(st.p.vx, st.p.vy)))
    assert np.all(np.abs(_momentum(st) - m0) < 1e-12 * scale), _momentum(st) - m0
    # and the test is not vacuous: viscosity and pressure did change the velocities
    assert abs(float(np.sum(st.p.vx ** 2 + st.p.vy ** 2)) - e0) > 0.05 * e0


def _energy(scheme, st):
    """Kinetic + internal energy, e(rho) = int p / rho^2 d rho of the Tait EOS."""
    p, nf = st.p, st.nf
    rho, m = p.rho[:nf], p.m[:nf]
    g, r0 = scheme.params.gamma, scheme.rho0
    B = scheme.c ** 2 * r0 / g
    e = B / r0 ** g * rho ** (g - 1) / (g - 1) + B / rho
    return float(np.sum(0.5 * m * (p.vx[:nf] ** 2 + p.vy[:nf] ** 2))), float(np.sum(m * e))


@pytest.mark.parametrize("density", ["continuity", "summation"])
def test_inviscid_box_conserves_energy_to_second_order_in_dt(density):
    # Without viscosity and delta-SPH, the pressure force and the compression it does pair
    # up, so kinetic + internal energy is conserved up to the integrator's error, which for
    # kick-drift-kick is O(dt^2): halving dt divides it by about 4 (measured 3.9 and 4.1).
    # The jittered box converts internal into kinetic energy (KE grows fourfold) meanwhile.
    errors = []
    for dt in (0.02, 0.01):
        scheme, st = _box(nu=1e-300, density=density, delta=0.0, dt=dt)
        st.p.vx *= 3
        st.p.vy *= 3
        k0, u0 = _energy(scheme, st)
        for _ in range(int(round(5.0 / dt))):
            scheme.step(st)
        k, u = _energy(scheme, st)
        assert k > 2 * k0  # the test is not vacuous
        errors.append(abs(k + u - k0 - u0) / k0)
    assert errors[1] < 0.02, errors
    assert errors[0] / errors[1] > 3.0, errors


def test_normal_only_walls_conserve_streamwise_momentum_full_walls_do_not():
    # Normal-only walls push along the wall normal (y) only, and slip walls exchange no viscous
    # momentum, so the fluid's x-momentum is conserved to round-off in the uniform channel;
    # the conventional (full) walls drag it (changes of order 1e-4 of it here).
    drift = {}
    for wall in ("normal_only", "full"):
        scheme, st = _state(["scene.name=uniform_channel", "scene.length=10",
                             "viscosity.name=none", "viscosity.nu=0", f"wall_model.name={wall}"])
        scheme.relax(st, 100)
        st.scene.initial_velocity(st.p, st.nf)
        m0 = _momentum(st)[0]
        for _ in range(300):
            scheme.step(st)
        drift[wall] = abs(_momentum(st)[0] - m0) / m0
    assert drift["normal_only"] < 1e-13, drift
    assert drift["full"] > 1e-5, drift


def test_plug_flow_along_normal_only_walls_keeps_its_density():
    # The exact solution of a uniform flow between slip walls is that nothing changes. With
    # the wall model's projection in the continuity equation too, sliding over the wall
    # particles' corrugation does not compress the first fluid rows: the density error stays
    # at the rest state's 3e-4 (measured). Unprojected continuity (or full walls) gives 2e-3.
    scheme, st = _state([*AT_REST])
    scheme.relax(st, scheme.params.relax_steps)
    st.scene.initial_velocity(st.p, st.nf)
    for _ in range(1000):
        scheme.step(st)
    err = np.abs(st.p.rho[: st.nf] / scheme.rho0 - 1)
    assert err.max() < 1e-3, err.max()


def test_continuity_matches_the_time_derivative_of_the_summation_density():
    # For a circular kernel and no walls, d/dt sum_b m_b W(x_a - x_b) = sum_b m_b v_ab . grad W
    # exactly: compare the continuity pass (delta = 0) with a central finite difference of the
    # summation density along the velocities.
    scheme, st = _box(density="continuity", delta=0.0)
    p, nf = st.p, st.nf
    scheme.summation_density(st, p.x, p.y)
    drho = np.zeros(nf)
    st.passes.continuity_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.vx, p.vy,
                              p.rho, nf, 0.0, 0.0, st.wall_prm, drho)
    eps = 1e-5
    rho = []
    for s in (eps, -eps):
        x, y = (p.x + s * p.vx) % 16, (p.y + s * p.vy) % 16
        scheme.summation_density(st, x, y)
        rho.append(p.rho[:nf].copy())
    fd = (rho[0] - rho[1]) / (2 * eps)
    assert np.max(np.abs(drho - fd)) < 1e-7 * np.max(np.abs(fd)) + 1e-9, np.max(np.abs(drho - fd))


def _m4_grad_brute(x, y, L):
    """grad_a W_ab for all pairs of a periodic box, straight from Eq. 2 (h = 1)."""
    rx = x[:, None] - x[None, :]
    ry = y[:, None] - y[None, :]
    rx -= L * np.rint(rx / L)
    ry -= L * np.rint(ry / L)
    r = np.hypot(rx, ry)
    q = np.where(r > 0, r, 1.0)
    dw = np.where(q < 1, -3 * q + 2.25 * q * q, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0))
    f = np.where(r > 0, 10 / (7 * np.pi) * dw / q, 0.0)
    return rx, ry, f * rx, f * ry


def test_delta_sph_term_matches_a_brute_force_sum():
    # D_a = delta h c sum_b (m_b / rho_b) 2 (rho_a - rho_b) r_ab . grad W / (r^2 + eta^2),
    # (Molteni & Colagrossi 2009) against an O(N^2) numpy sum with a non-uniform density.
    scheme, st = _box(density="continuity", delta=0.1)
    p, nf = st.p, st.nf
    rng = np.random.default_rng(5)
    p.rho[:] = scheme.rho0 * (1 + 0.01 * rng.standard_normal(nf))
    p.vx[:] = 0.0
    p.vy[:] = 0.0  # only the diffusion is left
    dhc, eta2 = 0.1 * 1.0 * scheme.c, 0.01
    drho = np.zeros(nf)
    st.passes.continuity_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.vx, p.vy,
                              p.rho, nf, dhc, eta2, st.wall_prm, drho)
    rx, ry, gx, gy = _m4_grad_brute(p.x, p.y, 16.0)
    rho = p.rho
    terms = (p.m / rho)[None, :] * 2 * (rho[:, None] - rho[None, :]) * (rx * gx + ry * gy) \
        / (rx * rx + ry * ry + eta2)
    ref = dhc * terms.sum(axis=1)
    assert np.max(np.abs(drho - ref)) < 1e-10 * np.max(np.abs(ref)), np.max(np.abs(drho - ref))
    # diffusion: it moves density from dense to sparse particles
    assert np.corrcoef(ref, rho - rho.mean())[0, 1] < -0.5


def test_short_rayleigh_run_recovers_nu():
    # nu = 0.5 is ten times this scheme's numerical viscosity at h = dx (nu_eff - nu measured
    # at 0.01-0.05 for nu = 0.25-0.5, seeds 0-3, continuity + delta-SPH), and the fit of the
    # erfc profile with the wall offset free scatters by +-0.02 between seeds: 0.1 holds that,
    # and a viscous operator off by a factor of 2 (or walls that drag nothing) fails it.
    cfg = load_config(CONFIG, [*QUIET, "scene.length=10", "viscosity.nu=0.5", "run.t_end=50",
                               "run.sample_every=5", "scene.fit_from=10"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert abs(m["nu_eff_ratio"] - 1) < 0.1, m["nu_eff_ratio"]
    # the velocity U is imposed near the first wall-particle row, half a spacing below y = 0
    assert -1.0 < m["wall_offset"] < 0.0, m["wall_offset"]


def test_time_step_above_the_cfl_bound_is_refused_exactly_there():
    # Rayleigh: U = 1, mach = 0.1 -> c = 10; h = 1: the CFL bound is 0.25 h / (c + U).
    bound = 0.25 / 11
    _state([f"scheme.dt={bound * 0.999}"])  # accepted
    with pytest.raises(UserError) as err:
        _state([f"scheme.dt={bound * 1.001}"])
    text = str(err.value)
    assert "scheme.dt" in text and "CFL" in text and f"{bound:.4g}" in text
    # a lower Mach number (faster sound) lowers the bound
    with pytest.raises(UserError, match="CFL"):
        _state(["scheme.mach=0.05", "scheme.dt=0.02"])


def test_time_step_above_the_viscous_bound_is_refused():
    nu = 10.0  # 0.125 h^2 / nu = 0.0125 < dt = 0.02 < the CFL bound
    with pytest.raises(UserError) as err:
        _state([f"viscosity.nu={nu}"])
    assert "scheme.dt" in str(err.value) and "viscous" in str(err.value)
    assert f"{0.125 / nu:.4g}" in str(err.value)


def test_cli_refuses_a_time_step_above_the_bound_with_exit_2(tmp_path, capsys):
    code = cli.main(["run", CONFIG, "--out", str(tmp_path / "run"), "--no-progress",
                     "--set", "scheme.dt=0.05", *sum([["--set", q] for q in QUIET], [])])
    assert code == 2
    err = capsys.readouterr().err
    assert "scheme.dt" in err and "Traceback" not in err
    assert not (tmp_path / "run" / "metrics.json").exists()


def test_force_bound_ends_the_run_as_unstable():
    # Velocities of 50 U with nu = 5 give viscous accelerations far above h / (4 dt)^2 = 156.
    scheme, st = _box(nu=5.0, density="summation", delta=0.0)
    st.p.vx *= 500
    st.p.vy *= 500
    with pytest.raises(Unstable, match="force bound"):
        scheme.step(st)


def test_delta_sph_with_summation_density_is_a_config_error():
    with pytest.raises(UserError, match="delta"):
        load_config(CONFIG, ["scheme.density=summation", "scheme.delta=0.1"])
    # left out, delta follows the density: 0.1 with continuity, 0 with summation
    assert load_config(CONFIG, ["scheme.density=summation"]).scheme.delta == 0.0
    assert load_config(CONFIG).scheme.delta == 0.1


def test_density_hook_keeps_the_continuity_density():
    # run.py samples through scheme.density(st, p.x, p.y): with continuity that must not
    # overwrite the integrated density by the summation one.
    scheme, st = _box(density="continuity", delta=0.1)
    for _ in range(20):
        scheme.step(st)
    rho = st.p.rho.copy()
    scheme.density(st, st.p.x, st.p.y)
    assert np.array_equal(rho, st.p.rho)
    assert not math.isclose(float(np.std(rho[: st.nf])), 0.0)
