"""sphlab.testing's checks that run a flow: check_scene and check_scheme pass every shipped
scene and scheme, and catch what they promise to catch."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab.registry import Params, registry
from sphlab.scenes.rayleigh import Rayleigh
from sphlab.schemes.density_homogenization import DensityHomogenization
from sphlab.testing import check_scene, check_scheme

SMALL_SCENES = {"rayleigh": dict(length=8, height=12, fit_from=1.0), "uniform_channel": dict(length=8),
                "parabolic_channel": dict(length=8), "annulus": dict(r_in=10, r_out=16),
                "stopped_plate": dict(length=6, height=12, t_stop=1.0, fit_from=1.0),
                "taylor_green": dict(length=20)}


@pytest.mark.parametrize("name", registry("scene").names())
def test_installed_scenes_pass(name):
    cls = registry("scene").get(name)
    check_scene(cls(cls.Params(**SMALL_SCENES.get(name, {}))))


# each shipped scheme in the settings whose pair terms are all antisymmetric, and in its default
CONSERVING = [("density_homogenization", {}), ("wcsph", {}),
              ("edac", dict(average_pressure=False, stress="conservative")),
              ("tvf", dict(stress="conservative")),
              ("projection_isph", dict(shift=0.0, gradient="symmetric"))]


@pytest.mark.parametrize("name,params", CONSERVING, ids=[c[0] for c in CONSERVING])
def test_installed_schemes_pass(name, params):
    cls = registry("scheme").get(name)
    check_scheme(cls(cls.Params(**params)))


def test_one_sided_terms_are_caught_as_momentum_drift():
    # edac's subtraction of each particle's mean pressure is not a pair exchange
    cls = registry("scheme").get("edac")
    with pytest.raises(AssertionError, match="linear momentum changed"):
        check_scheme(cls(cls.Params(average_pressure=True, stress="conservative")))
    check_scheme(cls(cls.Params(average_pressure=True)), conserves_momentum=False)


class _Pushed(DensityHomogenization):
    """Adds a uniform kick every step: momentum grows, and a lattice at rest moves."""

    name = "pushed_test"

    def step(self, st, at_rest=False):
        super().step(st, at_rest)
        st.p.vx[: st.nf] += 1e-3


class _Noisy(DensityHomogenization):
    """Stirs with unseeded randomness (of zero total momentum): two runs differ."""

    name = "noisy_test"

    def step(self, st, at_rest=False):
        super().step(st, at_rest)
        kick = np.random.default_rng().normal(0, 1e-3, st.nf)
        st.p.vy[: st.nf] += (kick - kick.mean()) * (st.p.m[0] / st.p.m[: st.nf])


def test_a_scheme_that_pushes_is_caught():
    with pytest.raises(AssertionError, match="linear momentum changed"):
        check_scheme(_Pushed())
    with pytest.raises(AssertionError, match="at rest reached speed"):
        check_scheme(_Pushed(), conserves_momentum=False)


class _OwnParams(DensityHomogenization):
    """Params of its own (plugin API 1's freedom): no relax_steps or skin for the engine."""

    name = "own_params_test"

    class Params(Params):
        dt: float = 0.25


def test_a_scheme_off_the_contract_is_caught_before_it_runs():
    with pytest.raises(AssertionError, match="do not derive from sphlab.schemes.SchemeParams"):
        check_scheme(_OwnParams)


def test_a_scheme_with_unseeded_randomness_is_caught():
    with pytest.raises(AssertionError, match="same seed differ"):
        check_scheme(_Noisy())


class _Orphans(Rayleigh):
    """Forgets its top wall in ``walls``: those particles would never get a velocity."""

    def build(self, kernel, rng):
        out = super().build(kernel, rng)
        self.walls = tuple(w for w in self.walls if w.name != "top")
        return out


class _Unflagged(Rayleigh):
    def measure(self, run):
        return {**super().measure(run), "nu_eff": None}


class _Inconsistent(Rayleigh):
    def measure(self, run):
        out = super().measure(run)
        return {**out, "nu_eff_ratio": out["nu_eff_ratio"] * 1.01}


class _NotFinite(Rayleigh):
    def measure(self, run):
        return {**super().measure(run), "nu_flux": float("nan")}


@pytest.mark.parametrize("cls,message", [
    (_Orphans, "belong to no wall"), (_Unflagged, "None without a nu_eff_flag"),
    (_Inconsistent, "is not nu_eff / nu"), (_NotFinite, "'nu_flux' is nan"),
])
def test_broken_scenes_are_caught(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_scene(cls(cls.Params(**SMALL_SCENES["rayleigh"])))
