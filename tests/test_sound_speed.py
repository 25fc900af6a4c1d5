"""The explicit schemes' sound speed comes from the scene's ``sound_speed_scale(nu)``, apart
from ``reference_speed()`` (the monitor's speed and the profile noise's unit): a slow viscous
flow can ask for a faster sound speed without changing what its runs are measured in."""

from __future__ import annotations

import pytest

from sphlab.errors import UserError
from sphlab.registry import registry
from sphlab.scenes.rayleigh import Rayleigh
from sphlab.state import State


class CreepingRayleigh(Rayleigh):
    """The Rayleigh flow whose sound speed is set against sqrt(nu U / dx) = 3 U, not U."""

    name = "creeping_rayleigh"

    def sound_speed_scale(self, nu: float) -> float:
        return 3.0 * self.reference_speed()


def _plugins(scene, scheme_name, dt):
    reg = lambda fam, name, **kw: registry(fam).get(name)(registry(fam).get(name).Params(**kw))  # noqa: E731
    return {"scene": scene, "scheme": reg("scheme", scheme_name, dt=dt),
            "kernel": reg("kernel", "m4"), "wall_model": reg("wall_model", "normal_only"),
            "viscosity": reg("viscosity", "morris", nu=0.15), "orientation": reg("orientation", "fixed")}


@pytest.mark.parametrize("scheme", ["wcsph", "edac", "tvf"])
def test_the_cfl_bound_follows_the_sound_speed_scale(scheme):
    base, creeping = Rayleigh(), CreepingRayleigh()
    for scene, c in ((base, 10.0), (creeping, 30.0)):  # mach 0.1
        plugins = _plugins(scene, scheme, 0.005)
        bound = plugins["scheme"].time_step_bounds_for(scene, plugins["kernel"],
                                                       plugins["viscosity"])["CFL"][0]
        assert bound == pytest.approx(0.25 * 1.0 / (c + 1.0), rel=1e-12)
    # dt = 0.02 is under the bound at c = 10 U (0.0227) and refused at c = 30 U (0.0081)
    assert not _plugins(base, scheme, 0.02)["scheme"].check(_plugins(base, scheme, 0.02))
    plugins = _plugins(creeping, scheme, 0.02)
    assert any("CFL" in line for line in plugins["scheme"].check(plugins))


def test_wcsph_runs_at_that_sound_speed_and_the_monitor_keeps_its_speed():
    plugins = _plugins(CreepingRayleigh(CreepingRayleigh.Params(height=8.0)), "wcsph", 0.005)
    st = State.from_plugins(plugins)
    scheme = plugins["scheme"]
    scheme.prepare(st)
    assert scheme.c == pytest.approx(30.0)
    assert st.scene.reference_speed() == 1.0
    plugins = _plugins(CreepingRayleigh(CreepingRayleigh.Params(height=8.0)), "wcsph", 0.02)
    with pytest.raises(UserError, match="CFL"):
        plugins["scheme"].prepare(State.from_plugins(plugins))
