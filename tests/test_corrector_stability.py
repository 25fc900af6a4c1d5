"""The corrector's linear stability analysis (sphlab/schemes/corrector_stability.py) against the
corrector itself: the lattice sum g(k) predicts the response of the engine's passes to a small
wave, and the bound on C dt separates runs that stay at rest from runs that blow up."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphlab.errors import UserError
from sphlab.particles import Particles
from sphlab.registry import registry
from sphlab.scenes.base import Scene
from sphlab.schemes.corrector_stability import (correction_bound, critical_lambda,
                                                lattice_response, lattice_sum)
from sphlab.space import Domain
from sphlab.state import State

N_SIDE = 16


class Lattice(Scene):
    """A doubly periodic square lattice at rest, spacing 1, optionally jittered."""

    name = "lattice_test"

    def __init__(self, jitter=0.0):
        super().__init__()
        self.amount = jitter

    def build(self, kernel, rng):
        g = np.arange(N_SIDE) + 0.5
        X, Y = np.meshgrid(g, g, indexing="ij")
        p = Particles.allocate(N_SIDE * N_SIDE)
        p.x[:] = (X.ravel() + rng.uniform(-self.amount, self.amount, X.size)) % N_SIDE
        p.y[:] = (Y.ravel() + rng.uniform(-self.amount, self.amount, X.size)) % N_SIDE
        return p, X.size, Domain((0.0, 0.0), (float(N_SIDE),) * 2, (True, True))


def kernel(name, **kw):
    cls = registry("kernel").get(name)
    return cls(cls.Params(**kw))


def state(k, scheme_params, jitter=0.0, seed=0, viscosity=None):
    scene = Lattice(jitter)
    regs = {f: registry(f) for f in ("viscosity", "wall_model", "orientation", "scheme")}
    cls = regs["scheme"].get("density_homogenization")
    scheme = cls(cls.Params(relax_steps=0, **scheme_params))
    visc = viscosity or regs["viscosity"].get("none")()
    st = State.from_plugins(dict(scene=scene, kernel=k, viscosity=visc,
                                 wall_model=regs["wall_model"].get("normal_only")(),
                                 orientation=regs["orientation"].get("fixed")(), scheme=scheme),
                            rng=np.random.default_rng(seed))
    scheme.prepare(st)
    return scheme, st


def test_critical_lambda_for_even_and_odd_iterations():
    assert critical_lambda(1) == pytest.approx(4 / 3)
    assert critical_lambda(3) == pytest.approx(1 + 3 ** (-1 / 3))
    assert critical_lambda(2) == critical_lambda(4) == 2.0
    # odd N approaches the even bound from below
    assert critical_lambda(1) < critical_lambda(3) < critical_lambda(9) < 2.0


@pytest.mark.parametrize("name, kw, mode", [
    ("m4", {"h": 1.0}, (2, 1)), ("m4", {"h": 1.3}, (3, 3)),
    ("elliptic", {"h": 1.0, "f": 0.6}, (1, 3)), ("elliptic", {"h": 1.3, "f": 0.6}, (0, 4)),
])
def test_lattice_sum_predicts_the_passes_response_to_a_small_wave(name, kw, mode):
    """x_a = x0_a + eps e cos(k . r_a) gives dv_a = -C eps (g . e) g cos(k . r_a) / rho0^2."""
    k = kernel(name, **kw)
    scheme, st = state(k, {"dt": 0.25, "correction": 1.0})
    kv = 2 * np.pi * np.array(mode) / N_SIDE
    p = st.p
    x0, y0 = p.x.copy(), p.y.copy()
    phase = np.cos(kv[0] * x0 + kv[1] * y0)
    eps, e = 1e-5, np.array([0.6, 0.8])
    x, y = x0 + eps * e[0] * phase, y0 + eps * e[1] * phase
    scheme.density(st, x, y)
    dv = np.zeros((2, st.nf))
    scheme.correct(st, x, y, 1.0, dv[0], dv[1])
    measured = dv @ phase / (phase @ phase)
    # the analysis' lattice sum at this k
    g = lattice_sum(k, 1.0, 1.0, *kv)
    predicted = -eps * (g @ e) * g / lattice_response(k, 1.0, 1.0, nk=2).rho0 ** 2
    assert np.linalg.norm(predicted) > 1e-7
    np.testing.assert_allclose(measured, predicted, rtol=2e-3, atol=1e-4 * np.abs(predicted).max())


def test_long_wave_factor_is_one_for_a_resolved_kernel_and_small_across_a_flat_one():
    assert lattice_response(kernel("m4", h=1.3), 1, 1).gamma_x == pytest.approx(1.0, abs=0.03)
    flat = lattice_response(kernel("elliptic", h=1.0, f=0.6), 1, 1)
    assert flat.gamma_x == pytest.approx(0.94, abs=0.03)
    assert flat.gamma_y < 0.15  # the "~10x weaker long-wave correction"


def _max_speed_after(k, n_iter, fraction, steps=60):
    """Fluid at rest on a jittered lattice, C at ``fraction`` of its linear bound."""
    scheme, st = state(k, {"dt": 0.25, "iterations": n_iter, "bound_fraction": fraction},
                       jitter=0.02, seed=1)
    for _ in range(steps):
        scheme.step(st)
        v = float(np.max(np.hypot(st.p.vx, st.p.vy)))
        if not np.isfinite(v) or v > 1.0:
            return math.inf
    return v


@pytest.mark.parametrize("n_iter", [1, 4])
def test_the_bound_separates_a_quiet_lattice_from_one_that_blows_up(n_iter):
    """Below the bound the jitter relaxes; above it the fastest mode grows (for N = 1 the bound
    is the odd-N one, 4/3 rather than 2: C at 0.9 of the even-N bound is already unstable)."""
    k = kernel("m4", h=1.0)
    assert _max_speed_after(k, n_iter, 0.8) < 0.05
    assert _max_speed_after(k, n_iter, 1.25) == math.inf
    if n_iter == 1:
        assert _max_speed_after(k, n_iter, 0.9 * 2 / critical_lambda(1)) == math.inf


def test_the_viscous_time_step_fraction_uses_the_kernels_short_axis():
    # the explicit predictor's bound 0.125 b^2 / nu; b^2 = h^2 (1 - f) for the elliptic kernel:
    # at f = 0.7, h = 1, nu = 0.15, dt = 0.25 the paper's f sweep sits exactly on it
    cls = registry("viscosity").get("morris")
    visc = cls(cls.Params(nu=0.15))
    for k, expect in ((kernel("m4", h=1.0), 0.25 * 0.15 / 0.125),
                      (kernel("elliptic", h=1.0, f=0.7), 0.25 * 0.15 / (0.125 * 0.3))):
        scheme, st = state(k, {"dt": 0.25, "iterations": 4}, viscosity=visc)
        assert scheme.describe(st)["viscous_dt_fraction"] == pytest.approx(expect, rel=1e-12)
    scheme, st = state(kernel("m4", h=1.0), {"dt": 0.25, "iterations": 4})
    assert scheme.describe(st)["viscous_dt_fraction"] == 0.0  # inviscid: no bound


def test_bound_fraction_and_mach_set_c_and_exclude_each_other():
    k = kernel("m4", h=1.0)
    resp = lattice_response(k, 1, 1)
    scheme, st = state(k, {"dt": 0.25, "iterations": 4, "bound_fraction": 0.5})
    assert scheme.strength == pytest.approx(0.5 * correction_bound(resp, 4, 0.25))
    assert scheme.describe(st)["corrector_bound_fraction"] == pytest.approx(0.5)
    scheme, st = state(k, {"dt": 0.25, "iterations": 4, "mach": 0.2})
    assert scheme.describe(st)["corrector_mach"] == pytest.approx(0.2)
    cls = registry("scheme").get("density_homogenization")
    with pytest.raises(ValueError, match="give one of correction, bound_fraction and mach"):
        cls.Params(correction=1.0, mach=0.2)


def test_mach_is_refused_for_a_kernel_that_decouples_the_layers():
    with pytest.raises(UserError, match="does not couple the particle layers"):
        state(kernel("elliptic", h=1.0, f=0.8), {"dt": 0.25, "mach": 0.2})
