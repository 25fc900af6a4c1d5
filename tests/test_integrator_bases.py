"""The two integrator bases (sphlab/schemes/kdk.py, predictor_corrector.py) against properties
of the integrators they claim to be, in a periodic box without walls or viscosity.

Kick-drift-kick is velocity Verlet: with forces of the positions alone (summation density,
pressure, no viscosity) it is time-reversible, so n steps, the velocities reversed, and n more
steps return every particle to its start up to round-off. A first-order update (kick, then
drift on the new velocity) is not: the same test sees its error. The predictor-corrector base
relaxes at rest without moving the clock and leaves the fluid at rest.
"""

from __future__ import annotations

import numpy as np
import pytest

from sphlab.registry import registries
from sphlab.schemes.kdk import KickDriftKick
from sphlab.space import wrap
from sphlab.state import State
from sphlab.testing import PeriodicBox, PeriodicBoxParams

STEPS = 30


def _state(scheme, seed=3):
    regs = registries()
    plugins = {"scene": PeriodicBox(PeriodicBoxParams(n=12, jitter=0.1, speed=0.05)),
               "scheme": scheme, "kernel": regs["kernel"].get("m4")(),
               "wall_model": regs["wall_model"].get("normal_only")(),
               "viscosity": regs["viscosity"].get("none")(),
               "orientation": regs["orientation"].get("fixed")()}
    st = State.from_plugins(plugins, rng=np.random.default_rng(seed))
    scheme.prepare(st)
    return st


def _wcsph(**params):
    cls = registries()["scheme"].get("wcsph")
    return cls(cls.Params(density="summation", delta=0.0, dt=0.02, relax_steps=0, **params))


def _there_and_back(scheme) -> float:
    """Largest periodic distance from the start after STEPS steps, v -> -v, STEPS steps."""
    st = _state(scheme)
    p, nf = st.p, st.nf
    x0, y0 = p.x[:nf].copy(), p.y[:nf].copy()
    for _ in range(STEPS):
        scheme.step(st)
    moved = float(np.max(np.hypot(p.x[:nf] - x0, p.y[:nf] - y0)))
    assert moved > 1e-3, moved  # the particles went somewhere
    p.vx[:nf] *= -1.0
    p.vy[:nf] *= -1.0
    for _ in range(STEPS):
        scheme.step(st)
    L = st.period
    dx = (p.x[:nf] - x0 + 0.5 * L[0]) % L[0] - 0.5 * L[0]
    dy = (p.y[:nf] - y0 + 0.5 * L[1]) % L[1] - 0.5 * L[1]
    return float(np.max(np.hypot(dx, dy)))


class _KickThenDrift(KickDriftKick):
    """wcsph's forces with a first-order step: a whole kick, then a drift on the new v."""

    name = "kick_then_drift_test"

    def step(self, st, at_rest=False):
        dt = self.params.dt
        self.forces(st, at_rest)
        self.kick(st, dt, at_rest)
        self.drift(st, dt, at_rest)
        st.t += dt
        st.step += 1


def test_kick_drift_kick_is_time_reversible_and_a_first_order_step_is_not():
    wcsph = _wcsph()
    back = _there_and_back(wcsph)
    assert back < 1e-11, back
    first = type("FirstOrder", (_KickThenDrift, type(wcsph)), {})(wcsph.params)
    assert _there_and_back(first) > 1e3 * max(back, 1e-15)


@pytest.mark.parametrize("name, params", [("density_homogenization", {"dt": 0.25, "iterations": 2}),
                                          ("projection_isph", {"dt": 0.1})])
def test_predictor_corrector_relaxes_at_rest_without_moving_the_clock(name, params):
    cls = registries()["scheme"].get(name)
    scheme = cls(cls.Params(**params))
    st = _state(scheme)
    p, nf = st.p, st.nf
    x0 = p.x[:nf].copy()
    st.t, st.step = 1.5, 6
    seen, update = [], st.orientation.update
    st.orientation.update = lambda s: (seen.append((s.t, s.step)), update(s))
    scheme.relax(st, 5)
    del st.orientation.update
    assert (st.t, st.step) == (1.5, 6)
    assert seen == [(1.5, 6)] * 5  # every step at rest starts at the same time
    assert np.all(p.vx[:nf] == 0.0) and np.all(p.vy[:nf] == 0.0)
    assert np.max(np.abs(p.x[:nf] - x0)) > 1e-6  # the corrector did move the jittered lattice
    scheme.step(st)
    assert st.t == 1.5 + params["dt"] and st.step == 7


def test_the_bases_wrap_what_they_move():
    """Both bases' steps leave every position inside the periodic box: the lattice shifted to
    the box's edge and drifting across it (a uniform velocity, which neither scheme resists)."""
    for scheme in (_wcsph(), registries()["scheme"].get("projection_isph")()):
        st = _state(scheme)
        p, nf, L = st.p, st.nf, st.period[0]
        p.x[:nf] = (p.x[:nf] + 0.45) % L  # the last column within 0.15 of the edge
        p.vx[:nf] += 0.5
        x0 = p.x[:nf].copy()
        for _ in range(5):
            scheme.step(st)
        assert np.any(st.p.x[:nf] < x0 - 0.5 * L)  # some particles did cross the edge
        x, y = st.p.x.copy(), st.p.y.copy()
        wrap(x, y, st.origin, st.period)
        assert np.array_equal(x, st.p.x) and np.array_equal(y, st.p.y)
