"""Schemes: how a state advances by one time step (the paper's density homogenisation, ...)."""

from typing import ClassVar

from ..registry import Plugin


class Scheme(Plugin):
    family = "scheme"
    # Families whose plugins a scheme cannot use, with the reason (checked when a run is set up).
    incompatible: ClassVar[dict] = {}

    @property
    def dt(self) -> float:
        return self.params.dt

    def prepare(self, state) -> None:
        """Called once before the first step (e.g. to set the target density)."""

    def relax(self, state, steps: int) -> None:
        """Relax an initial lattice at rest into a homogeneous distribution."""

    def step(self, state) -> None:
        raise NotImplementedError

    def describe(self, state) -> dict:
        """Metrics of the scheme's own settings as this run resolved them (after prepare)."""
        return {}

    @staticmethod
    def set_walls(state, t_next: float, at_rest: bool) -> None:
        """The wall particles' velocities for a step to ``t_next``: the scene's (the Rayleigh
        plate starts), or zero in the relaxation at rest."""
        if at_rest:
            state.p.vx[state.nf:] = 0.0
            state.p.vy[state.nf:] = 0.0
        else:
            state.scene.set_walls(state, t_next)
