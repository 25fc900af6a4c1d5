"""Projection ISPH (sphlab.schemes.projection_isph) against independent references: the
exact Laplacian of a quadratic field, the divergence the projection removes, conservation
laws, uniform flow between slip walls, Stokes' first problem, the order of the position
update on an exact path, Taylor-Green at half the shipped time step, and its documented bounds.

Every run here is small (a few hundred particles, a few hundred steps at most).
"""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.errors import UserError
from sphlab.particles import Particles
from sphlab.registry import registry
from sphlab.run import assemble, simulate
from sphlab.scenes.base import Scene
from sphlab.space import Domain
from sphlab.state import State

CONFIG = str(Path(__file__).resolve().parents[1] / "configs" / "rayleigh_projection_isph.yaml")
QUIET = ["run.snapshots=0", "run.figures=false"]
# A uniform channel, no viscosity: the Rayleigh config's scheme, kernel and walls.
CHANNEL = ["scene.name=uniform_channel", "scene.length=10", "viscosity.name=none",
           "viscosity.nu=0"]


@pytest.fixture(autouse=True)
def one_thread():
    """One numba thread, as sphlab run uses by default (and the same bits)."""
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
    """A doubly periodic box of fluid (a square lattice, jittered) with random velocities."""

    name = "isph_periodic_box_test"
    n = 16
    jitter = 0.2

    def build(self, kernel, rng):
        n, j = self.n, self.jitter
        g = np.arange(n) + 0.5
        X, Y = np.meshgrid(g, g, indexing="ij")
        p = Particles.allocate(n * n)
        p.x[:] = (X.ravel() + rng.uniform(-j, j, n * n)) % n
        p.y[:] = (Y.ravel() + rng.uniform(-j, j, n * n)) % n
        p.vx[:] = rng.normal(0, 0.1, n * n)
        p.vy[:] = rng.normal(0, 0.1, n * n)
        return p, n * n, Domain((0.0, 0.0), (float(n), float(n)), (True, True))


def _box(nu=0.1, jitter=0.2, **scheme_params):
    scene = PeriodicBox()
    scene.jitter = jitter
    visc = registry("viscosity").get("morris")
    cls = registry("scheme").get("projection_isph")
    scheme = cls(cls.Params(**scheme_params))
    st = State.from_plugins(dict(scene=scene, kernel=registry("kernel").get("m4")(),
                                 viscosity=visc(visc.Params(nu=nu)),
                                 wall_model=registry("wall_model").get("normal_only")(),
                                 orientation=registry("orientation").get("fixed")(),
                                 scheme=scheme), rng=np.random.default_rng(3))
    scheme.prepare(st)
    scheme.density(st, st.p.x, st.p.y)
    return scheme, st


def _momentum(st):
    p, nf = st.p, st.nf
    return np.array([np.sum(p.m[:nf] * p.vx[:nf]), np.sum(p.m[:nf] * p.vy[:nf])])


def _divergence(scheme, st, vx, vy):
    p, nf, w = st.p, st.nf, scheme.work
    ux, uy = np.zeros(len(p)), np.zeros(len(p))
    ux[:nf], uy[:nf] = vx, vy
    scheme.loops.divergence(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, ux, uy, p.rho,
                            nf, len(p), st.wall_prm, w["div"])
    return w["div"][:nf].copy()


def test_ppe_matrix_is_the_laplacian_of_a_quadratic_field():
    # On a regular lattice, -(K p)_a / m_a is Cummins & Rudman's div(grad p / rho); for
    # p = x^2 + 3 y^2 it is 8 / rho exactly in the continuum. The Brookshaw form is exact for
    # quadratics up to the kernel's discrete moments and the eta regulariser: 2 % measured on
    # the M4 lattice at h = dx (eta = 0.1 h alone is 1 %); a factor-2 slip in the
    # coefficient (8 / (rho_a + rho_b) instead of 8 / (rho_a + rho_b)^2 m_b, say) fails it.
    scheme, st = _box(jitter=0.0)
    p = st.p
    K = scheme.matrix(st)
    x, y = p.x - 8.0, p.y - 8.0  # centred: the minimum image keeps the quadratic local
    field = x * x + 3 * y * y
    lap = -(K @ field) / p.m
    inner = (np.abs(x) < 4) & (np.abs(y) < 4)  # away from the periodic seam of the quadratic
    exact = 8.0 / p.rho[inner]
    assert np.max(np.abs(lap[inner] / exact - 1)) < 0.03, np.max(np.abs(lap[inner] / exact - 1))
    # K is symmetric with zero row sums: the constant is its null space
    assert abs(K - K.T).max() < 1e-14 * abs(K).max()
    assert np.max(np.abs(K @ np.ones(len(p)))) < 1e-12 * abs(K).max()


def test_projection_removes_the_divergence_of_a_smooth_field():
    # A compressive smooth field v = (sin kx, sin ky) has div v = k (cos kx + cos ky), and the
    # PPE's exact pressure is p = -rho (cos kx + cos ky) / (k dt): on the lattice the solved
    # pressure is that to 0.5 % and one projection leaves 1.8 % of the divergence (measured).
    # On a lattice jittered by 0.05 h it leaves 48 %: the particle-scale divergence of the
    # disorder, which the approximate projection's Laplacian (not the divergence of its
    # gradient) cannot remove; docs/results.md.
    scheme, st = _box(jitter=0.0)
    p, nf = st.p, st.nf
    k = 2 * np.pi / 16
    vx, vy = np.sin(k * p.x), np.sin(k * p.y)
    d0 = np.linalg.norm(_divergence(scheme, st, vx, vy))
    scheme.project(st, vx, vy, 0.0)
    exact = -p.rho * (np.cos(k * p.x) + np.cos(k * p.y)) / (k * scheme.params.dt)
    pr = scheme.work["p"]
    assert np.max(np.abs(pr - exact)) < 0.01 * np.max(np.abs(exact))
    d1 = np.linalg.norm(_divergence(scheme, st, vx, vy))
    assert d1 < 0.05 * d0, d1 / d0
    # the projected field kept its solenoidal part: nearly nothing of a Taylor-Green field moves
    ux, uy = -np.cos(k * p.x) * np.sin(k * p.y), np.sin(k * p.x) * np.cos(k * p.y)
    vx, vy = ux.copy(), uy.copy()
    scheme.work["p"][:] = 0.0
    scheme.project(st, vx, vy, 0.0)
    assert np.max(np.hypot(vx - ux, vy - uy)) < 0.05, np.max(np.hypot(vx - ux, vy - uy))


def test_symmetric_gradient_conserves_linear_momentum_to_round_off():
    # The PPE's pressure enters through the symmetric gradient (antisymmetric pair terms) and
    # the viscous term is Morris's (antisymmetric too): without shifting (whose Taylor
    # correction of the velocity is not a pair exchange) momentum changes by round-off.
    scheme, st = _box(shift=0.0, gradient="symmetric", background=1.0)
    m0 = _momentum(st)
    e0 = float(np.sum(st.p.vx ** 2 + st.p.vy ** 2))
    for _ in range(100):
        scheme.step(st)
    scale = float(np.sum(st.p.m * np.hypot(st.p.vx, st.p.vy)))
    assert np.all(np.abs(_momentum(st) - m0) < 1e-12 * scale), _momentum(st) - m0
    # not vacuous: the projection and viscosity changed the velocities
    assert abs(float(np.sum(st.p.vx ** 2 + st.p.vy ** 2)) - e0) > 0.05 * e0


def test_difference_gradient_and_shifting_do_not_conserve_momentum():
    # The difference form (p_b - p_a) is not antisymmetric in (a, b) (its pair terms carry
    # 1 / rho_a and 1 / rho_b), nor is the shift's Taylor correction: both change momentum
    # beyond round-off, which is why they are documented as non-conservative.
    for params in (dict(shift=0.0, gradient="difference"), dict(shift=2.0, background=1.0)):
        scheme, st = _box(**params)
        m0 = _momentum(st)
        for _ in range(50):
            scheme.step(st)
        scale = float(np.sum(st.p.m * np.hypot(st.p.vx, st.p.vy)))
        assert np.max(np.abs(_momentum(st) - m0)) > 1e-10 * scale, params


def _plug(extra, steps=300):
    """The relaxed uniform channel: at rest for 50 steps, then the plug flow for ``steps``;
    (positions moved at rest?, largest |v - U| of the plug, rms of v - U at the end)."""
    scheme, st = _state([*CHANNEL, *extra])
    scheme.relax(st, scheme.params.relax_steps)
    p, nf = st.p, st.nf
    x0 = p.x.copy()
    for _ in range(50):
        scheme.step(st)
    moved = not (np.all(p.vx[:nf] == 0) and np.array_equal(p.x, x0))
    st.scene.initial_velocity(p, nf)
    U = float(np.mean(p.vx[:nf]))
    assert U > 0.5  # the uniform channel's plug flow
    dev = 0.0
    for _ in range(steps):
        scheme.step(st)
        dev = max(dev, float(np.max(np.hypot(p.vx[:nf] - U, p.vy[:nf]))))
    if "wall_model.name=full" not in extra:  # full walls shake particles through (below)
        assert st.scene.escaped(st) == 0
    return moved, dev, float(np.sqrt(np.mean((p.vx[:nf] - U) ** 2 + p.vy[:nf] ** 2)))


def test_rest_stays_at_rest_and_a_plug_flow_slides_along_normal_only_walls():
    # At rest, the divergence-free source is zero and so is the pressure: nothing moves (to
    # the bit). A uniform flow between slip walls is an exact solution, and with the wall
    # model's projection in the divergence the corrugated normal-only wall compresses nothing:
    # without shifting the plug keeps its speed to the bit. Conventional (full) walls drag
    # and shake it (measured at h = 1: 0.1 U, particles through the walls by step 100, the
    # solver failing by step 145; at the shipped h = 1.3: 0.08 U by step 100). The shifting
    # moves particles where the packing is uneven, but carries no velocity in a uniform flow:
    # its Taylor step sees the fluid's gradient (zero) and no slip wall's (whose particles
    # carry no velocity the flow continues into).
    moved, dev, rms = _plug(["scheme.shift=0"])
    assert not moved and dev == 0.0, dev
    moved, dev, rms = _plug(["scheme.shift=0", "wall_model.name=full"], steps=100)
    assert dev > 0.01, dev
    moved, dev, rms = _plug(["scheme.shift=2"])
    assert not moved  # the shift is D = 2 h |v| dt: none at rest
    assert dev == 0.0, dev


def test_shifting_keeps_the_density_of_a_plug_flow_along_the_walls():
    # The shift pushes particles down the concentration gradient; the wall particles count
    # with their lattice volume m / rho0. With their own summation density (low in the outer
    # wall rows) it pushed the fluid off the walls all along the run: the mean density error
    # of this plug flow reached 0.054 at t = 150 (and 0.1, unstable, at t = 177); with the
    # lattice volume it settles at 0.021-0.023 from t = 50 to 500 at h = 1, and reads 0.009 at
    # t = 150 at the shipped h = 1.3 (measured).
    cfg = load_config(CONFIG, [*QUIET, "scene.name=uniform_channel", "viscosity.name=none",
                               "viscosity.nu=0", "run.t_end=150", "run.sample_every=50"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert m["density_error_final"] < 0.035, m["density_error_final"]
    assert abs(m["velocity_retention"] - 1) < 1e-9, m["velocity_retention"]


def test_short_rayleigh_run_recovers_a_large_nu():
    # nu = 0.5 is large against the scheme's numerical viscosity (nu_eff / nu = 0.98 at the
    # paper's nu = 0.15 at h = 1, 0.99 at the shipped h = 1.3): the free erfc fit over
    # t = 10..40 recovers nu within 10 % (as for density homogenisation and WCSPH), the
    # surface fit within 10 % (measured at h = 1.3: 0.997 and 0.985).
    cfg = load_config(CONFIG, [*QUIET, "scene.length=8", "scene.height=24", "viscosity.nu=0.5",
                               "run.t_end=40", "run.sample_every=10", "scene.fit_from=10"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert abs(m["nu_eff_ratio"] - 1) < 0.10, m["nu_eff_ratio"]
    assert abs(m["nu_eff_ratio_fixed_offset"] - 1) < 0.10, m["nu_eff_ratio_fixed_offset"]
    assert m["ppe_iterations_mean"] > 0 and m["ppe_solve_time_s"] > 0


def test_a_solver_that_cannot_converge_ends_the_run_as_unstable():
    cfg = load_config(CONFIG, [*QUIET, "scene.length=8", "scene.height=12", "run.t_end=2",
                               "run.sample_every=1", "scheme.max_iterations=2",
                               "scheme.relax_steps=0"])
    m = simulate(cfg).metrics
    assert m["status"] == "unstable"
    reason = m["status_reason"]
    assert "did not converge" in reason and "scheme.max_iterations" in reason


def test_time_steps_above_the_bounds_are_refused():
    # Rayleigh: U = 1, h = 1: CFL 0.25 h / U = 0.25; nu = 0.15: viscous 0.125 / 0.15 = 0.833.
    h1 = ["kernel.h=1.0"]
    _state([*h1, "scheme.dt=0.2499"])
    with pytest.raises(UserError) as err:
        _state([*h1, "scheme.dt=0.2501"])
    assert "scheme.dt" in str(err.value) and "CFL" in str(err.value)
    with pytest.raises(UserError, match="viscous"):
        _state([*h1, "scheme.dt=0.2", "viscosity.nu=1.0"])  # 0.125 / 1 < 0.2 < 0.25
    # the elliptic kernel's minor axis sets the bound: beta = sqrt(0.4) at f = 0.6
    with pytest.raises(UserError, match="CFL"):
        _state([*h1, "scheme.dt=0.2", "kernel.name=elliptic", "kernel.f=0.6"])
    # the shipped h = 1.3: CFL 0.325; viscous 0.125 h^2 / nu = 0.211 at nu = 1
    _state(["scheme.dt=0.3249"])
    with pytest.raises(UserError, match="CFL"):
        _state(["scheme.dt=0.3251"])
    with pytest.raises(UserError, match="viscous"):
        _state(["scheme.dt=0.3", "viscosity.nu=1.0"])


def test_ppe_matrix_rows_are_the_pair_rows_with_an_elliptic_kernel():
    """With an elliptic kernel the passes loop over the neighbour rows refined to the
    ellipses (fewer than the circle's): the matrix's row pointers must count those rows, or
    its tail holds uninitialised column indices (a worker died in scipy's sparsetools).
    Checked against the structure it must have: one diagonal entry plus one per pair of the
    rows, every index in range, and a symmetric matrix (the pair rows are symmetric)."""
    scheme, st = _state(["kernel.name=elliptic", "kernel.f=0.6", "kernel.h=1.3",
                         "orientation.name=fixed"])
    st.p.theta[:] = np.random.default_rng(8).uniform(-np.pi, np.pi, len(st.p))
    st.update_tensor()
    counts = st.nl.rows.counts
    assert counts.sum() < st.nl.counts.sum()  # not vacuous: the rows are refined
    scheme.density(st, st.p.x, st.p.y)
    K = scheme.matrix(st)
    n = len(st.p)
    assert K.indptr[-1] == n + counts.sum()
    assert K.indices.min() >= 0 and K.indices.max() < n
    assert abs(K - K.T).max() < 1e-12 * abs(K).max()


class ForcedBox(PeriodicBox):
    """The periodic box on its square lattice at rest, pushed by the uniform force
    g(t) = g0 (cos t, sin t): the predictor adds each step's exact impulse, so the velocities
    at the step ends are exact, and a uniform velocity has no divergence (the pressure is
    zero): the path's error is the position update's own. Exact path from x0:
    x - x0 = g0 (1 - cos t), y - y0 = g0 (t - sin t)."""

    name = "isph_forced_box_test"
    jitter = 0.0
    g0 = 0.1

    def build(self, kernel, rng):
        p, nf, domain = super().build(kernel, rng)
        p.vx[:] = 0.0
        p.vy[:] = 0.0
        return p, nf, domain

    def predictor(self, st, vx, vy, dt):
        t, g = st.t, self.g0
        vx += g * (np.sin(t + dt) - np.sin(t))
        vy += g * (np.cos(t) - np.cos(t + dt))


def _forced_path_error(dt, T, mode):
    scene = ForcedBox()
    cls = registry("scheme").get("projection_isph")
    scheme = cls(cls.Params(dt=dt, shift=0.0, position_update=mode))
    visc = registry("viscosity").get("none")
    st = State.from_plugins(dict(scene=scene, kernel=registry("kernel").get("m4")(),
                                 viscosity=visc(visc.Params()),
                                 wall_model=registry("wall_model").get("normal_only")(),
                                 orientation=registry("orientation").get("fixed")(),
                                 scheme=scheme), rng=np.random.default_rng(3))
    scheme.prepare(st)
    x0, y0 = st.p.x.copy(), st.p.y.copy()
    for _ in range(int(round(T / dt))):
        scheme.step(st)
    assert st.t == pytest.approx(T)
    L, g = float(scene.n), scene.g0
    ex, ey = g * (1 - np.cos(T)), g * (T - np.sin(T))
    dx = (st.p.x - x0 - ex + L / 2) % L - L / 2
    dy = (st.p.y - y0 - ey + L / 2) % L - L / 2
    return float(np.max(np.hypot(dx, dy)))


@pytest.mark.parametrize("mode", ["trapezoid", "midpoint", "predictor"])
def test_centred_position_update_is_second_order(mode):
    # Given exact velocities at the step ends, x^(n+1) = x^n + dt (v^n + v^(n+1)) / 2 is the
    # trapezoid rule (error ~ dt^2): halving dt divides the path's error by 4, where the
    # first-order x^(n+1) = x^n + dt v^(n+1) (the right-end rule, error ~ dt) divides it by 2.
    T = 6.4  # one turn of the force and a little more: 64 and 128 steps
    e1, e2 = _forced_path_error(0.1, T, mode), _forced_path_error(0.05, T, mode)
    assert 3.6 < e1 / e2 < 4.4, (e1, e2, e1 / e2)
    f1, f2 = _forced_path_error(0.1, T, "euler"), _forced_path_error(0.05, T, "euler")
    assert 1.8 < f1 / f2 < 2.2, (f1, f2, f1 / f2)
    assert e1 < 0.1 * f1, (e1, f1)  # not vacuous: the centred update is the better one


TG_CONFIG = str(Path(__file__).resolve().parents[1] / "configs"
                / "taylor_green_projection_isph.yaml")


def test_shipped_taylor_green_setting_is_stable_at_half_the_time_step():
    # A small box (20 x 20, Re = 100 as shipped: nu = U L / 100) at dt = 0.05, half the
    # shipped dt, over two eddy turnovers: the run ends 'ok' and its decay rate is within
    # 10 % of the operator's own zero times nu (measured at L = 25: 0.978 nu_eff / nu against
    # operator_moment 0.972 at dt = 0.05; 0.968 / 0.971 at dt = 0.1).
    cfg = load_config(TG_CONFIG, [*QUIET, "scene.length=20", "viscosity.nu=0.2",
                                  "scheme.dt=0.05", "run.t_end=40", "run.sample_every=2"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    ratio = m["nu_decay"] / 0.2
    assert abs(ratio / m["operator_moment"] - 1) < 0.10, (ratio, m["operator_moment"])
