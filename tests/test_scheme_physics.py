"""The paper's scheme against independent references: conservation laws and analytic solutions.

Each run here is small (a few hundred to two thousand particles, tens of time units) so that
the suite stays fast; the paper-scale runs are in studies/ and docs/results.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from sphlab import testing
from sphlab.config import load_config
from sphlab.registry import registry
from sphlab.run import assemble, simulate
from sphlab.state import State

QUIET = ["run.snapshots=0", "run.figures=false"]


def _state(config: str, overrides=()):
    cfg = load_config(config, [*QUIET, *overrides])
    plugins = assemble(cfg)
    st = State.from_plugins(plugins, rng=np.random.default_rng(cfg.seed))
    plugins["scheme"].prepare(st)
    return plugins["scheme"], st


class PeriodicBox(testing.PeriodicBox):
    """sphlab.testing's wall-free box, jittered by 0.2 dx: the setting of the conservation tests
    (U = 1, as every scene's, for the strategies that read it)."""

    def __init__(self):
        super().__init__(self.Params(jitter=0.2))

    def reference_speed(self) -> float:
        return 1.0


def _box_state(viscosity: str = "morris"):
    regs = {fam: registry(fam) for fam in ("kernel", "wall_model", "viscosity", "orientation", "scheme")}
    kernel = regs["kernel"].get("m4")()
    visc = regs["viscosity"].get(viscosity)
    visc = visc(visc.Params(nu=0.1)) if viscosity != "none" else visc()
    scene = PeriodicBox()
    scheme_cls = regs["scheme"].get("density_homogenization")
    scheme = scheme_cls(scheme_cls.Params(dt=0.1, iterations=4, correction=2.0))
    st = State.from_plugins(dict(scene=scene, kernel=kernel, viscosity=visc, scheme=scheme,
                                 wall_model=regs["wall_model"].get("normal_only")(),
                                 orientation=regs["orientation"].get("fixed")()),
                            rng=np.random.default_rng(3))
    scheme.prepare(st)
    return scheme, st


def test_relaxed_lattice_density_within_one_percent_of_rho0():
    scheme, st = _state("configs/rayleigh.yaml", ["scene.length=8", "scene.height=12"])
    scheme.relax(st, 100)
    scheme.density(st, st.p.x, st.p.y)
    err = np.abs(st.p.rho[: st.nf] - scheme.rho0) / scheme.rho0
    assert err.max() < 0.01, err.max()
    # and the relaxation did move the particles off the jittered lattice's density errors
    assert err.mean() < 0.003


def test_corrector_conserves_linear_momentum_to_round_off():
    scheme, st = _box_state("none")
    p = st.p
    scheme.density(st, p.x, p.y)
    dvx, dvy = np.zeros(st.nf), np.zeros(st.nf)
    scheme.correct(st, p.x, p.y, 2.0, dvx, dvy)
    scale = np.sum(p.m[: st.nf] * np.hypot(dvx, dvy))
    assert scale > 1e-3  # the jittered box is far from homogeneous: real corrections
    assert abs(np.sum(p.m[: st.nf] * dvx)) < 1e-12 * scale
    assert abs(np.sum(p.m[: st.nf] * dvy)) < 1e-12 * scale


def test_full_steps_conserve_linear_momentum_in_a_periodic_box():
    scheme, st = _box_state("morris")
    m = st.p.m[: st.nf]
    p0 = np.array([np.sum(m * st.p.vx[: st.nf]), np.sum(m * st.p.vy[: st.nf])])
    for _ in range(20):
        scheme.step(st)
    p1 = np.array([np.sum(m * st.p.vx[: st.nf]), np.sum(m * st.p.vy[: st.nf])])
    ke = np.sum(m * (st.p.vx[: st.nf] ** 2 + st.p.vy[: st.nf] ** 2))
    assert ke > 0.1
    np.testing.assert_allclose(p1, p0, atol=1e-11)


def test_rayleigh_flow_recovers_a_large_physical_viscosity():
    """Stokes' first problem with nu = 0.5, large against the numerical viscosity: the joint
    erfc fit (wall offset free) over t = 10..40 recovers nu within 10 %, the paper's
    delta(0.01 U) estimate, a one-time, bin-interpolated reading, within 15 %."""
    cfg = load_config("configs/rayleigh.yaml", [*QUIET, "scene.length=8", "scene.height=24",
                                                "viscosity.nu=0.5", "run.t_end=40",
                                                "run.sample_every=10", "scene.fit_from=10"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert abs(m["nu_eff_ratio"] - 1) < 0.10, m["nu_eff_ratio"]
    assert abs(m["nu_delta_ratio"] - 1) < 0.15, m["nu_delta_ratio"]
    assert -1.0 < m["wall_offset"] < 0.0  # the effective no-slip plane lies inside the wall


def test_viscous_channel_decays_as_one_dimensional_diffusion():
    """The parabola between slip walls with nu = 0.5 diffuses as u_t = nu u_yy, du/dy = 0."""
    cfg = load_config("configs/parabolic_channel.yaml", [
        *QUIET, "scene.length=8", "scheme.dt=0.25",
        "viscosity.name=morris", "viscosity.nu=0.5", "run.t_end=50", "run.sample_every=10"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert abs(m["nu_num"] / 0.5 - 1) < 0.05, m["nu_num"]


def test_annulus_angular_momentum_drift_is_bounded():
    cfg = load_config("configs/annulus.yaml", [*QUIET, "scene.r_out=34", "run.t_end=25",
                                               "run.sample_every=5"])
    m = simulate(cfg).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert abs(m["angular_momentum_rel_drift"]) < 1e-3, m["angular_momentum_rel_drift"]


@pytest.mark.parametrize("overrides, expect", [
    (["scheme.bound_fraction=null", "scheme.correction=100"], "density error"),
    # a fixed C with a huge dt: C dt = 8, far beyond the corrector's bound (~1.8)
    (["scheme.bound_fraction=null", "scheme.correction=1.6", "scheme.dt=5.0"], ""),
])
def test_a_deliberately_unstable_config_ends_as_unstable_not_as_an_exception(overrides, expect):
    cfg = load_config("configs/rayleigh.yaml", [*QUIET, "scene.length=8", "scene.height=12",
                                                "run.t_end=20", *overrides])
    m = simulate(cfg).metrics
    assert m["status"] == "unstable"
    assert expect in m["status_reason"]
    assert m["n_steps"] < round(20 / cfg.scheme.dt)
