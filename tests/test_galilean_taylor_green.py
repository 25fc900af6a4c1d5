"""Galilean invariance on Taylor-Green: the vortex in a frame moving at Uf along x
(``scene.frame_velocity``) against the vortex at rest, for every scheme.

The scene adds Uf to the fluid and reads the mode in the co-moving frame (-2 (u - Uf)
cos(k (x - Uf t)), binned in y), so a scheme that is Galilean invariant decays the same A(t)
at every Uf. Each run: a 20 x 20 box at Re = U L / nu = 100 (nu = 0.2), the shipped config's
scheme, kernel (M4, h = dx) and dt, the glass start, seed 0, three eddy turnovers, Uf = U = 1.
Each tolerance is set from the measured difference at the same seed, beside the spread of the
same run at seed 1 (the run's own noise); the numbers are at each entry of TOLERANCE.

Every scheme relaxes at rest (run.py zeroes the fluid's velocity before the relaxation), so
the glass the mode is laid on is the same at every Uf:
:func:`test_the_relaxation_does_not_carry_the_boost`.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.errors import UserError
from sphlab.registry import registry
from sphlab.run import assemble, simulate
from sphlab.scenes.taylor_green import TaylorGreen, TaylorGreenParams

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SMALL = ["run.snapshots=0", "run.figures=false", "scene.length=20", "viscosity.nu=0.2",
         "run.t_end=60", "run.sample_every=2"]
NU = 0.2
# case -> (config, overrides)
SCHEMES = {
    "density_homogenization": ("taylor_green.yaml", []),
    "wcsph": ("taylor_green_wcsph.yaml", []),
    "projection_isph": ("taylor_green_projection_isph.yaml", []),  # Lind shifting, shift = 2
    "edac": ("taylor_green_edac.yaml", []),  # the advective stress, edac's default
    "tvf_advective": ("taylor_green_tvf.yaml", ["scheme.stress=advective"]),
    "tvf": ("taylor_green_tvf.yaml", []),  # Adami's conservative stress, tvf's default
}
_RUNS: dict = {}


def run(case: str, frame: float, seed: int = 0) -> tuple[dict, np.ndarray]:
    """(metrics, A(t) over A(0)) of the small box in a frame moving at ``frame``."""
    key = (case, frame, seed)
    if key not in _RUNS:
        config, over = SCHEMES[case]
        res = simulate(load_config(str(CONFIGS / config), [*SMALL, *over, f"seed={seed}",
                                                           f"scene.frame_velocity={frame:g}"]))
        scene = TaylorGreen(TaylorGreenParams(length=20.0))
        amp = np.array([scene.amplitude(y, u) for _, y, u in res.samples])
        _RUNS[key] = res.metrics, amp / amp[0]
    return _RUNS[key]


def frame_difference(case: str) -> tuple[float, float, dict, dict]:
    """(nu_decay at Uf = 1 over Uf = 0, - 1; max |A_1(t) / A_0(t) - 1|; the two metrics)."""
    m0, a0 = run(case, 0.0)
    m1, a1 = run(case, 1.0)
    assert m0["status"] == "ok" and m1["status"] == "ok", (m0["status_reason"],
                                                            m1["status_reason"])
    n = min(a0.size, a1.size)
    rate, series = m1["nu_decay"] / m0["nu_decay"] - 1.0, float(np.max(np.abs(a1[:n] / a0[:n] - 1)))
    print(f"{case}: frame rate {rate:.3g} series {series:.3g} noise_final "
          f"{m0['noise_final']:.3g} -> {m1['noise_final']:.3g}")
    return rate, series, m0, m1


# ---------------------------------------------------------------------------------------------
# The scene in the moving frame, without a run


def shifted_state(frame: float, t: float):
    """A lattice carrying the mode at rest (jitter 0), translated by Uf t, with Uf added."""
    scene = TaylorGreen(TaylorGreenParams(length=20.0, start="lattice", jitter=0.0,
                                          frame_velocity=frame))
    p, nf, _ = scene.build(registry("kernel").get("m4")(), np.random.default_rng(0))
    scene.initial_velocity(p, nf)
    p.x[:nf] = (p.x[:nf] + frame * t) % 20.0
    return scene, SimpleNamespace(p=p, nf=nf, t=t)


def test_the_boost_adds_the_frame_velocity_and_the_profile_subtracts_it():
    rest, st0 = shifted_state(0.0, 0.0)
    moving, st1 = shifted_state(1.0, 13.7)
    assert moving.boostable
    assert np.allclose(st1.p.vx[:st1.nf] - 1.0, st0.p.vx[:st0.nf], atol=1e-12)
    (y0, u0), (y1, u1) = rest.profile(st0), moving.profile(st1)
    assert np.allclose(y0, y1) and np.allclose(u0, u1, atol=1e-12)  # the mode, advected
    assert moving.amplitude(y1, u1) == pytest.approx(1.0, rel=1e-9)
    # the streamline the `scene` orientation follows moves with the frame
    x, y = st1.p.x[:st1.nf], st1.p.y[:st1.nf]
    assert np.allclose(moving.streamline_angle(x, y, t=13.7),
                       rest.streamline_angle(st0.p.x[:st0.nf], y), atol=1e-12)


def test_the_scene_orientation_is_refused_in_a_moving_frame():
    """The strategy calls streamline_angle(x, y) without the time, and the streamlines move
    with the frame: refused before the run, not followed at t = 0's place."""
    over = [*SMALL, "kernel.name=elliptic", "orientation.name=scene"]
    assemble(load_config(str(CONFIGS / "taylor_green.yaml"), over))  # at rest: fine
    with pytest.raises(UserError, match="frame_velocity"):
        assemble(load_config(str(CONFIGS / "taylor_green.yaml"),
                             [*over, "scene.frame_velocity=1"]))


# ---------------------------------------------------------------------------------------------
# Every scheme, at rest and in a frame moving at U

# Measured at seed 0 (frame: Uf = 1 against 0; seed: seed 1 against seed 0, both at rest):
#   density_homogenization     frame: rate 7e-13, series 4e-12    seed: rate 0.16, series 0.17
#   wcsph                      frame: rate 1e-12, series 9e-12    seed: rate 0.02, series 0.21
#   projection_isph            frame: rate 5.7e-4, series 2.2e-2  seed: rate 4.2e-3, series 2.2e-2
#   edac                       frame: rate 3e-13,  series 1.5e-12  seed: rate 3.6e-3, series 3.3e-2
#   tvf, advective stress      frame: rate 8e-11,  series 1.5e-10  seed: rate 4.5e-2, series 0.11
# All but projection_isph are invariant to round-off (tolerance 1e-8): edac's and tvf's were
# not (4.5e-3 and 3.4e-2 in the rate) until the transport schemes' first step took v~ = v
# (the relaxation's v~ against the flow's v made the first stress -rho v v). projection_isph
# differs by no more than its seed-to-seed spread (tolerance about twice the measured
# difference).
# projection_isph's shifting, D = shift h |v| dt (sphlab/schemes/isph_loops.py), takes the
# lab-frame speed, so it is not invariant by construction; at the shipped setting (h = 1.3 dx,
# midpoint update, difference gradient) the difference stays within the seed spread (at the
# former setting, h = dx, background 1, it was -25 % in the rate).
TOLERANCE = {
    "density_homogenization": {"rate": 1e-8, "series": 1e-8},
    "wcsph": {"rate": 1e-8, "series": 1e-8},
    "projection_isph": {"rate": 0.005, "series": 0.04},
    "edac": {"rate": 1e-8, "series": 1e-8},
    "tvf_advective": {"rate": 1e-8, "series": 1e-8},
}


@pytest.mark.parametrize("case", list(TOLERANCE))
def test_a_galilean_invariant_scheme_decays_the_same_in_a_moving_frame(case):
    rate, series, _, _ = frame_difference(case)
    tol = TOLERANCE[case]
    assert abs(rate) < tol["rate"], (case, rate)
    assert series < tol["series"], (case, series)


def test_tvf_with_adamis_stress_depends_on_the_frame():
    """Expected and documented: Adami's stress (1/rho) div(rho v (v~ - v)) carries
    v div(rho (v~ - v)) / rho, so fluid translating at Uf picks up Uf (dt/2) div b from the
    background-pressure push (issue 25, point 4); the advective form (v~ - v) . grad v has no
    such term (invariant above). Measured at Uf = 1 (relaxed at rest): decay rate +16.1 %,
    amplitude series up to 27 % apart, final profile noise 0.011 -> 0.014 (seed spread: rate
    3 %, series 11 %)."""
    rate, series, m0, m1 = frame_difference("tvf")
    assert rate > 0.06, rate
    assert series > 0.15, series
    assert m1["noise_final"] > m0["noise_final"], (m0["noise_final"], m1["noise_final"])


def test_the_relaxation_does_not_carry_the_boost():
    """The relaxed particles (the first sample's profile, which the run reads at t = 0 from
    them) are the same at every frame velocity."""
    over = [*SMALL, "run.t_end=0.02", "run.sample_every=0.02"]
    first = {}
    for frame in (0.0, 1.0):
        res = simulate(load_config(str(CONFIGS / "taylor_green_wcsph.yaml"),
                                   [*over, f"scene.frame_velocity={frame:g}"]))
        first[frame] = res.samples[0][2]
    assert np.allclose(first[0.0], first[1.0], rtol=0, atol=1e-9)
