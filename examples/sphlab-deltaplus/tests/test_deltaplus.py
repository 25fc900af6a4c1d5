"""delta-plus SPH against sphlab's scheme checks, a brute-force shift, WCSPH's own bits and the
two flows it ships configs for."""

from pathlib import Path

import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.registry import registry
from sphlab.run import simulate
from sphlab.state import State
from sphlab.testing import PeriodicBox, check_scheme
from sphlab_deltaplus import DeltaPlus

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _plugins(scene, scheme):
    """``scene`` and ``scheme`` with M4 at h = dx = 1, normal-only walls, Morris nu = 0.1."""
    get = lambda family, name, **kw: registry(family).get(name)(  # noqa: E731
        registry(family).get(name).Params(**kw))
    return {"scene": scene, "scheme": scheme, "kernel": get("kernel", "m4"),
            "wall_model": get("wall_model", "normal_only"),
            "viscosity": get("viscosity", "morris", nu=0.1),
            "orientation": get("orientation", "fixed")}


def _state(scheme, jitter=0.3, speed=0.1, n=16, seed=0):
    """A prepared state of ``scheme`` in sphlab's periodic test box (M4, h = dx = 1, Morris)."""
    plugins = _plugins(PeriodicBox(PeriodicBox.Params(n=n, jitter=jitter, speed=speed)), scheme)
    st = State.from_plugins(plugins, rng=np.random.default_rng(seed))
    scheme.prepare(st)
    return st


def _m4_grad(rx, ry, h=1.0):
    """grad_a W_ab of the M4 spline, support 2h, written out apart from sphlab's kernel."""
    r = np.hypot(rx, ry)
    q = r / h
    dw = np.where(q < 1, -3 * q + 2.25 * q * q, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0))
    scale = 10 / (7 * np.pi * h ** 3) * dw / np.where(r > 0, r, 1.0)
    return scale * rx, scale * ry


def _m4_w(rx, ry, h=1.0):
    q = np.hypot(rx, ry) / h
    w = np.where(q < 1, 1 - 1.5 * q * q + 0.75 * q ** 3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0))
    return 10 / (7 * np.pi * h * h) * w


def test_it_passes_the_scheme_checks():
    # finite, momentum to round-off (the shift moves positions only), the same bits from the
    # same seed, a square lattice at rest kept at rest
    check_scheme(DeltaPlus)


def test_the_shift_is_the_papers_sum_over_every_pair():
    scheme = DeltaPlus(DeltaPlus.Params(shift_r=0.2, shift_n=4))
    st = _state(scheme)
    p, nf, L = st.p, st.nf, st.period[0]
    sx, sy = scheme.shift_xy
    st.neighbors_at(p.x, p.y)
    scheme.loops.shift_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho, nf, True,
                            scheme.coef, 0.2, 4.0, scheme.w_dx, sx, sy)
    rx = p.x[:, None] - p.x[None, :]
    ry = p.y[:, None] - p.y[None, :]
    rx -= L * np.round(rx / L)
    ry -= L * np.round(ry / L)
    gx, gy = _m4_grad(rx, ry)
    f = (1 + 0.2 * (_m4_w(rx, ry) / _m4_w(1.0, 0.0)) ** 4) * (p.m / p.rho)[None, :]
    # CFL Ma (2h)^2 with CFL = c dt / h, Ma = U / c: U dt (2h)^2 / h
    coef = st.scene.reference_speed() * scheme.params.dt * 4.0
    assert scheme.coef == pytest.approx(coef, rel=1e-12)
    want_x, want_y = -coef * np.sum(f * gx, axis=1), -coef * np.sum(f * gy, axis=1)
    scale = np.max(np.hypot(want_x, want_y))
    assert scale > 1e-4  # a jittered box is shifted
    assert np.max(np.abs(sx - want_x)) < 1e-12 * scale
    assert np.max(np.abs(sy - want_y)) < 1e-12 * scale


def test_at_walls_the_shift_takes_the_wall_particles_whole_with_the_mirrored_density():
    # a jittered Rayleigh channel with walls that mirror the fluid's density: every pair as in
    # the paper, a fluid-wall term with rho_w := rho_a, summed here over every pair
    walls = registry("wall_model").get("normal_only")
    rayleigh = registry("scene").get("rayleigh")
    scheme = DeltaPlus(DeltaPlus.Params())
    plugins = _plugins(rayleigh(rayleigh.Params(height=8.0, jitter=0.3)), scheme)
    plugins["wall_model"] = walls(walls.Params(wall_density="mirror"))
    st = State.from_plugins(plugins, rng=np.random.default_rng(1))
    scheme.prepare(st)
    p, nf, L = st.p, st.nf, st.period[0]
    sx, sy = scheme.shift_xy
    st.neighbors_at(p.x, p.y)
    scheme.loops.shift_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho, nf,
                            False, scheme.coef, 0.2, 4.0, scheme.w_dx, sx, sy)
    rx = p.x[:nf, None] - p.x[None, :]
    ry = p.y[:nf, None] - p.y[None, :]
    rx -= L * np.round(rx / L)
    gx, gy = _m4_grad(rx, ry)
    rho_b = np.where(np.arange(len(p))[None, :] < nf, p.rho[None, :], p.rho[:nf, None])
    f = (1 + 0.2 * (_m4_w(rx, ry) / _m4_w(1.0, 0.0)) ** 4) * p.m[None, :] / rho_b
    tx, ty = f * gx, f * gy
    wall = np.arange(len(p)) >= nf
    want_x, want_y = -scheme.coef * tx.sum(axis=1), -scheme.coef * ty.sum(axis=1)
    scale = np.max(np.hypot(want_x, want_y))
    assert scale > 1e-4 and np.max(np.abs(ty[:, wall].sum(axis=1))) > 1e-3  # the walls push
    assert np.max(np.abs(sx - want_x)) < 1e-12 * scale
    assert np.max(np.abs(sy - want_y)) < 1e-12 * scale


def test_the_coefficient_follows_the_flow_speed_not_the_sound_speed():
    # CFL Ma = (c dt / h)(U / c) = U dt / h: a scene that raises c (sound_speed_scale) leaves it
    class FastSound(PeriodicBox):
        def sound_speed_scale(self, nu):
            return 3.0 * self.reference_speed()

    scheme = DeltaPlus(DeltaPlus.Params(dt=0.005))
    plugins = _plugins(FastSound(FastSound.Params(n=16, jitter=0.3, speed=0.25)), scheme)
    st = State.from_plugins(plugins, rng=np.random.default_rng(0))
    scheme.prepare(st)
    assert scheme.c == pytest.approx(3.0 / scheme.params.mach)
    assert scheme.coef == pytest.approx(1.0 * 0.005 * 4.0, rel=1e-12)  # U dt (2h)^2 / h, U = 1


def test_without_the_shift_and_with_the_tait_eos_it_is_wcsph_bit_for_bit():
    wcsph = registry("scheme").get("wcsph")
    sa, sb = wcsph(wcsph.Params()), DeltaPlus(DeltaPlus.Params(eos="tait", shift=0.0))
    a, b = _state(sa), _state(sb)
    for _ in range(20):
        sa.step(a)
        sb.step(b)
    for key in ("x", "y", "vx", "vy", "rho"):
        assert np.array_equal(getattr(a.p, key), getattr(b.p, key)), key
    # with the shift on, one step from the same state puts every particle where wcsph's step
    # does plus its shift (the end-of-step kick changes velocities only)
    sa, sb = wcsph(wcsph.Params()), DeltaPlus(DeltaPlus.Params(eos="tait"))
    a, b = _state(sa), _state(sb)
    sa.step(a)
    sb.step(b)
    L = a.period[0]
    for pos, shift in ((a.p.x, sb.shift_xy[0]), (a.p.y, sb.shift_xy[1])):
        moved = (getattr(b.p, "x" if pos is a.p.x else "y") - pos + 0.5 * L) % L - 0.5 * L
        assert np.max(np.abs(moved - shift)) < 1e-12
    assert np.max(np.abs(sb.shift_xy)) > 1e-4


def _density_spread(st):
    """The relative spread of the summation density, a measure of the particles' disorder."""
    rho = np.zeros(len(st.p))
    st.neighbors_at(st.p.x, st.p.y)
    st.passes.density_pass(st.kernel.shape(0.0), st.kern, st.nl.rows, st.p.x, st.p.y,
                           st.period, st.p.m, len(st.p), rho)
    return float(np.std(rho) / np.mean(rho))


def test_shifting_alone_orders_a_jittered_box():
    # ten shifts of a jittered box at rest, nothing else moving: a Fickian shift down the
    # gradient of the particle concentration evens the summation density out
    scheme = DeltaPlus(DeltaPlus.Params())
    st = _state(scheme, jitter=0.35, speed=0.25)
    start = _density_spread(st)
    for _ in range(10):
        scheme.after_drift(st, at_rest=False)
    assert _density_spread(st) < 0.5 * start


def test_the_shift_orders_a_stirred_box_faster_than_wcsph():
    # the same jittered box with random velocities (U = 1), 100 steps with and without it
    spread = {}
    for shift in (0.0, 1.0):
        scheme = DeltaPlus(DeltaPlus.Params(shift=shift))
        st = _state(scheme, jitter=0.35, speed=0.25)
        start = _density_spread(st)
        for _ in range(100):
            scheme.step(st)
        spread[shift] = _density_spread(st)
    assert spread[1.0] < 0.8 * spread[0.0] < 0.8 * start


@pytest.mark.parametrize("config, sets", [
    ("rayleigh.yaml", {"scene": {"name": "rayleigh", "height": 16.0, "fit_from": 4.0},
                       "run": {"t_end": 8.0, "sample_every": 2.0}}),
    ("taylor_green.yaml", {"scene": {"name": "taylor_green", "length": 16, "glass_jitter": 0.3},
                           "viscosity": {"name": "morris", "nu": 0.16},
                           "run": {"t_end": 24.0, "sample_every": 2.0}}),
])
def test_its_configs_run_ok_shortened(tmp_path, config, sets):
    import yaml

    cfg = yaml.safe_load((CONFIGS / config).read_text())
    for section, values in sets.items():
        cfg[section] = {**cfg.get(section, {}), **values}
    cfg["scheme"]["relax_steps"] = 40
    cfg["run"].update(snapshots=0, figures=False)
    path = tmp_path / config
    path.write_text(yaml.safe_dump(cfg))
    result = simulate(load_config(path))
    assert result.metrics["status"] == "ok", result.metrics["status_reason"]
    assert 0.0 < result.metrics["shift_max_dx"] < 0.1
    assert np.isfinite(result.metrics["nu_eff_ratio"])
