"""The scene contract a plugin author writes against (docs/plugins.md): public wall groups,
wall velocity laws over a step, measure() given the whole run, scene-level monitor bounds,
kernel.h as a length, and per-sample diagnostics as plugins."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.diagnostics import sampled
from sphlab.diagnostics.sampled import Diagnostic
from sphlab.errors import UserError
from sphlab.registry import Registry, registries
from sphlab.run import assemble, simulate
from sphlab.scenes.rayleigh import Rayleigh
from sphlab.state import State

SMALL = ["scene.length=6", "scene.height=8", "run.snapshots=0", "run.figures=false",
         "scheme.relax_steps=2", "run.t_end=1", "run.sample_every=0.25"]
CONFIGS = ["configs/rayleigh.yaml", "configs/uniform_channel.yaml",
           "configs/parabolic_channel.yaml", "configs/annulus.yaml", "configs/taylor_green.yaml"]


@pytest.mark.parametrize("config", CONFIGS)
def test_every_scene_names_its_walls_and_they_cover_the_wall_particles(config):
    overrides = {"configs/annulus.yaml": ["scene.r_in=6", "scene.r_out=12", "scene.circulation=6"],
                 "configs/taylor_green.yaml": ["scene.length=8"]}.get(config, ["scene.length=6"])
    st = State.from_plugins(assemble(load_config(config, overrides)))
    p, nf, n = st.p, st.nf, len(st.p)
    covered = np.zeros(n, int)
    for wall in st.scene.walls:
        covered[wall.index] += 1
        assert np.all(p.kind[wall.index] == 1), wall.name
        assert np.all(p.noslip[wall.index] == int(wall.noslip)), wall.name
        assert np.allclose(np.hypot(p.nx[wall.index], p.ny[wall.index]), 1.0), wall.name
    assert np.all(covered[:nf] == 0) and np.all(covered[nf:] == 1)  # each wall particle once
    names = [w.name for w in st.scene.walls]
    assert len(names) == len(set(names))


def test_the_rayleigh_plate_moves_from_the_first_step_and_only_the_plate():
    st = State.from_plugins(assemble(load_config("configs/rayleigh.yaml", SMALL)))
    bottom, top = st.scene.walls
    st.scene.set_walls(st, -0.25, 0.0)
    assert np.all(st.p.vx[st.nf:] == 0.0)
    st.scene.set_walls(st, 0.0, 0.25)
    assert np.all(st.p.vx[bottom.index] == 1.0) and np.all(st.p.vx[top.index] == 0.0)
    assert np.all(st.p.vy[st.nf:] == 0.0)


class RecordingRayleigh(Rayleigh):
    """Measures what the run hands to measure(): the scheme's dt, the time series, the state."""

    name = "recording_rayleigh_test"
    monitor_defaults = {"max_noise": 1e-12}  # any profile is noisier: unstable at once

    def measure(self, run):
        return {"seen_dt": run.plugins["scheme"].dt, "seen_rows": len(run.timeseries),
                "seen_nf": run.state.nf, "seen_nu": run.nu,
                "seen_last_t": float(run.times[-1])}


@pytest.fixture
def recording(use_registries):
    real = registries()
    use_registries({fam: [e.cls for e in reg.entries.values()]
                    + ([RecordingRayleigh] if fam == "scene" else [])
                    for fam, reg in real.items()})


@pytest.mark.usefixtures("recording")
def test_a_scene_bound_applies_unless_the_config_sets_its_own():
    cfg = load_config("configs/rayleigh.yaml", [*SMALL, "scene.name=recording_rayleigh_test"])
    res = simulate(cfg)
    assert res.metrics["status"] == "unstable" and "profile noise" in res.metrics["status_reason"]
    res = simulate(load_config("configs/rayleigh.yaml", [
        *SMALL, "scene.name=recording_rayleigh_test", "run.monitor.max_noise=1.0"]))
    assert res.metrics["status"] == "ok", res.metrics["status_reason"]
    # and measure() saw the whole run: its plugins, its time series and its final state
    m = res.metrics
    assert m["seen_dt"] == 0.25 and m["seen_nu"] == 0.15
    assert m["seen_rows"] == 5 and m["seen_last_t"] == pytest.approx(1.0)
    assert m["seen_nf"] == m["n_particles"]


class _DiffusionTimed(Rayleigh):
    """Runs for a diffusion time: t_end = 0.5 / nu, a sample every 0.25 / nu."""

    def duration(self, plugins):
        nu = plugins["viscosity"].nu
        return 0.5 / nu, 0.25 / nu


def test_a_scene_sets_its_duration_from_nu_unless_the_config_does():
    untimed = [o for o in SMALL if not o.startswith(("run.t_end", "run.sample_every"))]
    untimed += ["run.t_end=null", "run.monitor.max_noise=1.0"]  # the config's 250 left out
    for extra, t_end, samples in (([], 1.0, 3), (["run.t_end=0.5"], 0.5, 2)):
        cfg = load_config("configs/rayleigh.yaml", [*untimed, "viscosity.nu=0.5", *extra])
        plugins = assemble(cfg)
        plugins["scene"] = _DiffusionTimed(plugins["scene"].params)
        res = simulate(cfg, plugins=plugins)
        assert res.metrics["status"] == "ok", res.metrics["status_reason"]
        assert res.metrics["t_end"] == pytest.approx(t_end), extra
        assert [round(s[0], 9) for s in res.samples] == [0.5 * i for i in range(samples)], extra


@pytest.mark.parametrize("h, dx, ok", [(1.0, 1.0, True), (1.3, 0.5, True), (0.2, 1.0, False),
                                       (5.0, 1.0, False), (0.2, 0.5, False)])
def test_kernel_h_is_a_length_checked_against_the_spacing(h, dx, ok):
    cfg = load_config("configs/rayleigh.yaml", [f"kernel.h={h}", f"scene.dx={dx}",
                                                "scene.length=20"])
    if ok:
        assemble(cfg)
        return
    with pytest.raises(UserError) as exc:
        assemble(cfg)
    (line,) = [p for p in exc.value.problems if p.startswith("kernel.h")]
    assert f"is {h / dx:.3g} particle spacings (scene.dx = {dx:g})" in line


class Enstrophy(Diagnostic):
    """A third party's per-sample number: the sum of squared velocity differences, a stand-in
    for any new diagnostic."""

    name = "velocity_spread_test"

    def sample(self, st, scheme):
        vx = st.p.vx[: st.nf]
        return {"velocity_spread": float(vx.max() - vx.min())}

    def summary(self, rows, st):
        return {"velocity_spread_final": rows[-1]["velocity_spread"]}


def test_a_new_diagnostic_is_a_plugin_and_needs_no_edit_of_the_run(monkeypatch):
    reg = sampled.diagnostics  # the installed ones, plus ours
    installed = [type(d) for d in reg()]
    fake = Registry("diagnostic", sampled.GROUP)
    for cls in [*installed, Enstrophy]:
        fake.add(cls, "tests")
    monkeypatch.setattr(sampled, "_DIAGNOSTICS", fake)
    res = simulate(load_config("configs/rayleigh.yaml", SMALL))
    assert res.metrics["status"] == "ok"
    spreads = [row["velocity_spread"] for row in res.timeseries]
    assert spreads[0] == 0.0 and spreads[-1] > 0.1  # at rest at t = 0; then dragged by the plate
    assert res.metrics["velocity_spread_final"] == spreads[-1]
    # sphlab's own diagnostics are plugins too, and still there
    assert {"conservation", "order"} <= {d.name for d in installed}
    assert "psi6_final" in res.metrics and "kinetic_energy" in res.timeseries[-1]


def test_a_scene_gives_no_initial_pressure_unless_it_knows_one():
    # The default is None: a scheme with a pressure state then starts from its own equilibrium.
    st = State.from_plugins(assemble(load_config("configs/rayleigh.yaml", SMALL)))
    assert st.scene.initial_pressure(st.p, st.nf, 1.0) is None


def test_taylor_green_initial_pressure_balances_the_vortex():
    # The exact field holds the inviscid balance (u . grad) u = -grad p / rho0 at t = 0 (the
    # viscous term only decays the mode): checked by central differences of the scene's own
    # velocity and pressure at random points, for any rho0 (p scales with it).
    from sphlab.particles import Particles

    st = State.from_plugins(assemble(load_config("configs/taylor_green.yaml", ["scene.length=8"])))
    scene, rho0, h = st.scene, 1.7, 1e-5
    rng = np.random.default_rng(1)
    x, y = rng.uniform(0, 8, 50), rng.uniform(0, 8, 50)

    def fields(xs, ys):
        p = Particles.allocate(xs.size)
        p.x[:], p.y[:] = xs, ys
        scene.initial_velocity(p, xs.size)
        return p.vx.copy(), p.vy.copy(), scene.initial_pressure(p, xs.size, rho0)

    u, v, pr = fields(x, y)
    (ue, ve, pe), (uw, vw, pw) = fields(x + h, y), fields(x - h, y)
    (un, vn, pn), (us, vs, ps) = fields(x, y + h), fields(x, y - h)
    adv_x = u * (ue - uw) / (2 * h) + v * (un - us) / (2 * h)
    adv_y = u * (ve - vw) / (2 * h) + v * (vn - vs) / (2 * h)
    assert np.max(np.abs(adv_x)) > 0.1  # the vortex's acceleration is there to balance
    assert np.allclose(adv_x, -(pe - pw) / (2 * h) / rho0, atol=1e-8)
    assert np.allclose(adv_y, -(pn - ps) / (2 * h) / rho0, atol=1e-8)
    # the pressure is lowest at the vortex centres (kx, ky = 0, pi), where the flow turns
    assert np.isclose(float(fields(np.array([0.0]), np.array([0.0]))[2][0]), -rho0 / 2)


class _CrossFlow(Rayleigh):
    """Bins the cross-stream velocity v along x, a second profile beside u(y)."""

    name = "cross_flow_test"

    def extra_profiles(self, st):
        return {"v": ("x", *self._bin_x(st, st.p.vy)), "speed": ("y", *self.profile(st))}

    @staticmethod
    def _bin_x(st, values):
        x = st.p.x[: st.nf]
        edges = np.linspace(x.min(), x.max() + 1e-9, 5)
        idx = np.digitize(x, edges) - 1
        sums, counts = np.bincount(idx, values[: st.nf], 4), np.bincount(idx, None, 4)
        return 0.5 * (edges[1:] + edges[:-1]), sums / counts

    def measure(self, run):
        t, centres, v = run.profiles["v"][-1]
        _, brute = self._bin_x(run.state, run.state.p.vy)  # the final state, binned again here
        return {"seen_v_times": [s[0] for s in run.profiles["v"]],
                "seen_v_err": float(np.abs(v - brute).max()), "seen_v_last_t": t,
                "seen_speed_is_u": all(np.array_equal(a[2], b[2]) for a, b in
                                       zip(run.profiles["speed"], run.samples))}


class _BadlyNamed(Rayleigh):
    def extra_profiles(self, st):
        return {"V x": ("x", np.zeros(1), np.zeros(1))}


class _Fickle(Rayleigh):
    """A second profile from the second sample on: its list would be shorter than samples."""

    def extra_profiles(self, st):
        return {"v": ("x", np.zeros(1), np.zeros(1))} if st.t > 0 else {}


def test_a_scene_gives_more_profiles_than_one_and_they_are_written(tmp_path, monkeypatch):
    """A second binned field at every sample reaches measure() (the last one equals the final
    state binned independently) and the run's directory, column by column."""
    import pandas as pd

    from sphlab.config import to_dict
    from sphlab.output import write_run

    cfg = load_config("configs/rayleigh.yaml", [*SMALL, "run.monitor.max_noise=1.0"])
    plugins = assemble(cfg)
    plugins["scene"] = _CrossFlow(plugins["scene"].params)
    res = simulate(cfg, plugins=plugins)
    m = res.metrics
    assert m["status"] == "ok", m["status_reason"]
    assert m["seen_v_times"] == [s[0] for s in res.samples] and len(res.samples) == 5
    assert m["seen_v_last_t"] == res.samples[-1][0] and m["seen_v_err"] == 0.0
    assert m["seen_speed_is_u"]
    drawn = {}
    monkeypatch.setattr("sphlab.figures.profile_evolution",
                        lambda path, samples, cfg, metrics, coord: drawn.update(coord=coord))
    write_run(tmp_path, to_dict(cfg), res, figures=True)
    assert drawn == {"coord": "y"}  # the scene's own profile figure, not the last extra's axis
    v = pd.read_csv(tmp_path / "profiles_v.csv")
    assert list(v.columns) == ["t", "x", "v"] and len(v) == 4 * 5
    assert np.allclose(v["v"].to_numpy()[-4:], res.extra["v"][1][-1][2], rtol=0, atol=1e-15)
    assert list(pd.read_csv(tmp_path / "profiles_speed.csv").columns) == ["t", "y", "speed"]
    plugins["scene"] = _BadlyNamed(plugins["scene"].params)
    res = simulate(cfg, plugins=plugins)
    assert res.metrics["status"] == "failed" and "'V x'" in res.metrics["status_reason"]
    plugins["scene"] = _Fickle(plugins["scene"].params)
    res = simulate(cfg, plugins=plugins)
    assert res.metrics["status"] == "failed" and "first sample" in res.metrics["status_reason"]
