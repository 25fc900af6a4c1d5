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
