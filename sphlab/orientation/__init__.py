"""Orientation strategies: the direction of each fluid particle's kernel major axis.

A strategy fills ``particles.theta`` (the major axis's angle from x) once per time step, before
the corrector; it sees the particles, the current neighbour list, the scene and the time
``state.t`` (a strategy that turns axes at a rate needs the time since its last update). Only elliptic
kernels care; for a circular kernel every strategy is equivalent.
"""

from typing import ClassVar

from ..registry import Plugin


class Orientation(Plugin):
    family = "orientation"
    # True when the strategy needs the neighbour list at x(t) (e.g. neighbourhood averages).
    needs_neighbors: ClassVar[bool] = False
    # True when the strategy also sets how flat each kernel is, through state.flatten()
    # (fractions of the kernel's anisotropy, 0: circular), besides the axes.
    sets_flattening: ClassVar[bool] = False

    def update(self, state) -> None:
        """Set ``state.p.theta[:state.nf]`` for the step about to be taken."""
        raise NotImplementedError

    def initialize(self, state) -> None:
        """Set the axes from the initial flow before the relaxation (default: one update)."""
        self.update(state)
