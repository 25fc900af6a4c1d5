"""Galilean invariance on the uniform channel: ``scene.frame_velocity`` Uf for every scheme.

The same flow is set in a frame moving at -Uf: the fluid starts at U + Uf and both slip walls
move at Uf (sphlab/scenes/channel.py, uniform_channel.py); the profile and the measures are
taken in the frame of the walls (vx - Uf). A Galilean-invariant scheme then gives the same
particles (x - Uf t, mod the periodic length) and the same profile at Uf = 0 and Uf = U, to
round-off; a scheme that depends on the frame is named here with the dependence it has, so
that the test fails (and the docs must change) the day it goes away.

Round-off is amplified as the particles' motion is chaotic: a difference of 1e-15 grows ~100x
per 25 time units in the full-size channel (density homogenisation, measured: 4e-13 at t = 50,
2e-5 at t = 100, the realisations apart by t = 150). These runs stop at t = 10, where two
invariant runs agree to 1e-12 (measured below 1e-13).

The runs here relax at rest and then set the flow, as ``sphlab run`` does, but with the fluid
at rest in the relaxation: ``sphlab.run`` sets the initial velocity before relaxing (for the
orientation's start) and the damped relaxation of the kick-drift-kick schemes (wcsph, edac,
tvf) takes its first step with it, moving the fluid by dt (U + Uf) past walls at rest, so
through ``simulate`` their relaxed lattices at Uf = 0 and U differ by that step (density
homogenisation and projection ISPH zero the velocity first; their ``simulate`` runs agree
exactly, tested below). Small scenes: an 8 x 12 channel, ~150 particles, seconds per test.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sphlab.cli import main
from sphlab.config import load_config
from sphlab.monitor import profile_noise
from sphlab.run import assemble, simulate
from sphlab.scenes.base import RunRecord
from sphlab.scenes.uniform_channel import UniformChannel
from sphlab.schemes import transport
from sphlab.state import State

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
QUIET = ["run.snapshots=0", "run.figures=false"]
SMALL = ["scene.length=8", "scene.height=12"]
# The uniform channel from a Rayleigh config: its scheme, kernel and walls, no viscosity.
CHANNEL = ["scene.name=uniform_channel", "viscosity.name=none", "viscosity.nu=0", *SMALL]
T_END, EVERY = 10.0, 2.0
EXACT = 1e-9  # invariant: measured below 1e-13 (profiles) and 1e-12 (positions) at t = 10

# scheme id -> (config, overrides); the configs' own dt (wcsph, edac, tvf 0.02; DH 0.05, ISPH 0.1)
INVARIANT = {
    "density_homogenization": ("uniform_channel.yaml", SMALL),
    "wcsph": ("rayleigh_wcsph.yaml", CHANNEL),
    "projection_isph_no_shift": ("rayleigh_projection_isph.yaml", [*CHANNEL, "scheme.shift=0"]),
    "edac": ("rayleigh_edac.yaml", CHANNEL),
    "tvf_advective": ("rayleigh_tvf.yaml", [*CHANNEL, "scheme.stress=advective"]),
    # p_b = 0: v~ = v and no stress; invariant since the first step takes v~ = v (before, the
    # relaxation's v~ with the flow's v made profiles 1e-4 U apart)
    "tvf_no_background": ("rayleigh_tvf.yaml", [*CHANNEL, "scheme.background=0"]),
}


pytestmark = pytest.mark.usefixtures("one_thread")  # tests/conftest.py


class HeldWalls(UniformChannel):
    """The uniform channel whose walls slide along themselves (``Wall.moves`` False)."""

    def build(self, kernel, rng):
        built = super().build(kernel, rng)
        self.walls = tuple(dataclasses.replace(w, moves=False) for w in self.walls)
        return built


def boosted(config: str, overrides, uf: float, t_end: float = T_END, every: float = EVERY,
            held: bool = False):
    """(samples, measures, state, scheme) of a uniform-channel run at frame_velocity ``uf``: relaxed at
    rest, then the flow set and stepped to t_end, the profile sampled every ``every``; ``held``:
    the walls carry the frame's velocity and stay in place."""
    cfg = load_config(str(CONFIGS / config), [*QUIET, *overrides, f"scene.frame_velocity={uf}"])
    plugins = assemble(cfg)
    if held:
        plugins["scene"] = HeldWalls(plugins["scene"].params)
    scheme, scene = plugins["scheme"], plugins["scene"]
    st = State.from_plugins(plugins, rng=np.random.default_rng(cfg.seed))
    scheme.prepare(st)
    scene.initial_velocity(st.p, st.nf)  # the orientation's start, as sphlab.run's
    st.orientation.initialize(st)
    st.update_tensor()
    st.p.vx[:st.nf] = 0.0  # relaxed at rest (the module docstring)
    scheme.relax(st, scheme.params.relax_steps)
    scene.initial_velocity(st.p, st.nf)
    samples = []

    def sample():
        scheme.density(st, st.p.x, st.p.y)
        samples.append((st.t, *scene.profile(st)))

    sample()
    n, stride = int(round(t_end / scheme.dt)), int(round(every / scheme.dt))
    for k in range(1, n + 1):
        scheme.step(st)
        st.t = k * scheme.dt
        if k % stride == 0:
            sample()
    return samples, scene.measure(RunRecord(samples, 0.0, [], st, plugins)), st, scheme


def in_frame(st, uf: float):
    """Every particle's position in the frame moving at uf (x - uf t, wrapped)."""
    L = st.period[0]
    return (st.p.x - uf * st.t) % L, st.p.y.copy(), L


def apart(a, b, L) -> float:
    """Largest distance between the same particles of two runs (periodic in x)."""
    dx = (a[0] - b[0] + 0.5 * L) % L - 0.5 * L
    return float(np.max(np.hypot(dx, a[1] - b[1])))


def profile_gap(s0, s1) -> float:
    return max(float(np.nanmax(np.abs(a[2] - b[2]))) for a, b in zip(s0, s1))


@pytest.mark.parametrize("scheme", list(INVARIANT))
def test_invariant_schemes_read_the_same_in_a_moving_frame(scheme):
    config, overrides = INVARIANT[scheme]
    s0, m0, st0, _ = boosted(config, overrides, 0.0)
    s1, m1, st1, _ = boosted(config, overrides, 1.0)
    assert st1.t == pytest.approx(T_END) and len(s1) == len(s0) == 6
    assert profile_gap(s0, s1) < EXACT, profile_gap(s0, s1)
    assert apart(in_frame(st0, 0.0), in_frame(st1, 1.0), st0.period[0]) < EXACT
    for key in ("velocity_retention", "profile_rms_deviation", "near_wall_retention"):
        assert m1[key] == pytest.approx(m0[key], abs=EXACT), key
    # the fluid does carry the boost: its mean lab velocity is U + Uf
    assert np.mean(st1.p.vx[:st1.nf]) == pytest.approx(2.0, abs=0.01)


def test_walls_move_with_the_frame_and_wrap_around():
    # The wall particles drift at Uf (by exactly Uf t, wrapped into the periodic length) and
    # keep their rows and normals, whatever the scheme's own drift (DH, ISPH and KDK each move
    # them in their own step).
    for config, overrides in (INVARIANT["density_homogenization"], INVARIANT["wcsph"],
                              INVARIANT["projection_isph_no_shift"]):
        cfg = load_config(str(CONFIGS / config), [*QUIET, *overrides, "scene.frame_velocity=1"])
        plugins = assemble(cfg)
        scheme = plugins["scheme"]
        st = State.from_plugins(plugins, rng=np.random.default_rng(0))
        scheme.prepare(st)
        x0, y0, ny0 = st.p.x[st.nf:].copy(), st.p.y[st.nf:].copy(), st.p.ny[st.nf:].copy()
        st.scene.initial_velocity(st.p, st.nf)
        n = int(round(9.0 / scheme.dt))  # 9 spacings: past the 8-long strip's end
        for k in range(1, n + 1):
            scheme.step(st)
            st.t = k * scheme.dt
        L = st.period[0]
        assert np.all((st.p.x[st.nf:] >= 0) & (st.p.x[st.nf:] < L))
        shift = (st.p.x[st.nf:] - x0 - st.t) % L
        assert np.all(np.minimum(shift, L - shift) < 1e-9), cfg.scheme.name
        assert np.array_equal(st.p.y[st.nf:], y0) and np.array_equal(st.p.ny[st.nf:], ny0)
        assert np.all(st.p.vx[st.nf:] == 1.0) and np.all(st.p.vy[st.nf:] == 0.0)


@pytest.mark.parametrize("scheme", list(INVARIANT))
def test_walls_held_in_place_carry_their_velocity_and_stay_put(scheme):
    # A wall that slides along itself (a lid): every scheme's drift leaves its particles where
    # they were built while they carry the frame's velocity into the pair terms. Periodic in x,
    # the held walls' flow is the moving walls' with the wall lattice at another phase.
    config, overrides = INVARIANT[scheme]
    s1, _, st1, _ = boosted(config, overrides, 1.0)
    s_held, _, st, _ = boosted(config, overrides, 1.0, held=True)
    built = st.scene.build(st.kernel, np.random.default_rng(0))[0]
    nf = st.nf
    assert np.array_equal(st.p.x[nf:], built.x[nf:]) and np.array_equal(st.p.y[nf:], built.y[nf:])
    assert np.all(st.p.vx[nf:] == 1.0) and np.all(st.p.vy[nf:] == 0.0)
    assert not np.array_equal(st.p.x[:nf], built.x[:nf])  # the fluid did move
    # measured at t = 10: 1.1e-3 U (DH), 3e-4 (tvf advective), under 1e-4 or 0 for the rest
    assert profile_gap(s1, s_held) < 5e-3


def test_tvf_with_adamis_stress_depends_on_the_frame():
    # Adami et al.'s (1/rho) div A carries v div(rho (v~ - v)) / rho, which depends on v itself
    # (sphlab/schemes/transport.py, "stress"): a uniform flow gains v (dt / 2) div b wherever
    # the background pressure moves particles, v the fluid's speed in the frame of the run.
    # The same flow (walls sliding at U under the fluid) is noisier the faster the fluid moves
    # in that frame, and nearly quiet with the fluid at rest and the walls moving (Uf = -U):
    # measured at t = 10, profile noise 0.006 / 0.046 / 0.066 U at Uf = -U / 0 / U, profiles
    # apart by 0.09 U (Uf = 0 against U). It is no wall effect: the advective form (above)
    # agrees to round-off. When this fails, tvf has become invariant: say so in
    # docs/decisions.md and move it to INVARIANT.
    assert "on the frame" in " ".join(transport.__doc__.split())
    runs = {uf: boosted("rayleigh_tvf.yaml", CHANNEL, uf) for uf in (-1.0, 0.0, 1.0)}
    (s0, _, st0, _), (s1, _, st1, _) = runs[0.0], runs[1.0]
    assert profile_gap(s0, s1) > 0.02, profile_gap(s0, s1)
    assert apart(in_frame(st0, 0.0), in_frame(st1, 1.0), st0.period[0]) > 0.05
    noise = {uf: profile_noise(run[0][-1][2], 1.0) for uf, run in runs.items()}
    assert noise[-1.0] < 0.5 * noise[0.0] and noise[0.0] < noise[1.0], noise


def test_projection_isph_shifting_depends_on_the_frame():
    # Lind et al.'s shift D = shift h |v| dt (Skillen et al.'s form; sphlab/schemes/
    # projection_isph.py) takes the particle's speed in the frame of the run: at Uf = U the
    # same flow is shifted twice as far. The velocity stays uniform (the shift carries v by
    # (dr . grad) v, zero here), so the profile agrees; the particles do not. Without the
    # shift they agree to round-off (test above).
    s0, _, st0, isph0 = boosted("rayleigh_projection_isph.yaml", CHANNEL, 0.0)
    s1, _, st1, isph1 = boosted("rayleigh_projection_isph.yaml", CHANNEL, 1.0)
    assert profile_gap(s0, s1) < EXACT
    assert apart(in_frame(st0, 0.0), in_frame(st1, 1.0), st0.period[0]) > 1e-4
    big0, big1 = isph0.stats["max_shift"], isph1.stats["max_shift"]
    assert big1 > 1.5 * big0, (big0, big1)


def test_simulate_reads_the_measures_in_the_frame():
    # Through the whole run (relaxation, samples, measures, monitor): density homogenisation
    # relaxes with the fluid at rest, so its runs at Uf = 0 and U agree to round-off in every
    # measure; the profile is in the frame (near U, not U + Uf).
    out = {}
    for uf in (0.0, 1.0):
        cfg = load_config(str(CONFIGS / "uniform_channel.yaml"),
                          [*QUIET, *SMALL, "run.t_end=10", "run.sample_every=2",
                           f"scene.frame_velocity={uf}"])
        res = simulate(cfg)
        assert res.metrics["status"] == "ok", res.metrics["status_reason"]
        out[uf] = res
    m0, m1 = out[0.0].metrics, out[1.0].metrics
    for key in ("velocity_retention", "profile_rms_deviation", "near_wall_retention",
                "noise_final"):
        assert m1[key] == pytest.approx(m0[key], abs=EXACT), key
    assert np.nanmean(out[1.0].samples[-1][2]) == pytest.approx(1.0, abs=0.01)


def test_a_scene_without_a_moving_frame_refuses_one(capsys):
    assert main(["validate", str(CONFIGS / "rayleigh.yaml"),
                 "--set", "scene.frame_velocity=1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert "scene.frame_velocity" in err[0] and "'rayleigh'" in err[0], err
    assert main(["validate", str(CONFIGS / "uniform_channel.yaml"),
                 "--set", "scene.frame_velocity=1"]) == 0
