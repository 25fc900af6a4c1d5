"""The state a scheme advances: particles, the domain, kernel tensors and the neighbour list.

The assembled plugins sit here too, so that a scheme step reads as the paper's algorithm and
never needs to know which plugins it was given.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .kernels.tensor import fill_tensor
from .neighbors import NeighborList
from .particles import Particles
from .schemes.passes import max_shift
from .space import Domain
from .specialize import engine_passes


@dataclass
class State:
    p: Particles
    nf: int  # fluid particles are p[:nf]; wall particles follow
    domain: Domain
    kernel: object
    viscosity: object
    wall_model: object
    orientation: object
    scene: object
    skin: float = 0.3
    t: float = 0.0
    step: int = 0
    # per-particle kernel tensors G (see sphlab.kernels.tensor) and sigma * det G
    g: tuple = ()
    sdet: np.ndarray = None
    nl: NeighborList = None
    period: np.ndarray = None
    origin: np.ndarray = None
    stats: dict = field(default_factory=lambda: {"rebuilds": 0})
    # velocities of every particle as the viscous terms see them (WallModel.viscous_velocities)
    ghost_vx: np.ndarray = None
    ghost_vy: np.ndarray = None

    def __post_init__(self):
        self.period = self.domain.period
        self.origin = self.domain.origin
        n = len(self.p)
        self.g = tuple(np.zeros(n) for _ in range(4))
        self.sdet = np.zeros(n)
        self.ghost_vx, self.ghost_vy = np.zeros(n), np.zeros(n)
        self.iso = not self.kernel.anisotropic
        # the engine's compiled loops with this run's kernel, wall model and viscosity bound in
        self.passes = engine_passes(self.kernel, self.wall_model, self.viscosity)
        self.update_tensor(force=True)
        self.nl = NeighborList(self.kernel.radius, self.skin, n_first=self.nf)
        self.nl.allocate(self.p.x, self.p.y, self.origin, self.period)

    def update_tensor(self, force: bool = False) -> None:
        """G from each particle's orientation; an isotropic kernel's G never changes."""
        if self.iso and not force:
            return
        a, b = self.kernel.axes()
        fill_tensor(self.p.theta, a, b, *self.g)
        self.sdet[:] = self.kernel.sigma / (a * b)

    def neighbors_at(self, x, y):
        """The neighbour table, rebuilt only when some particle moved more than skin / 2."""
        nl = self.nl
        if nl.ref_x is None or max_shift(x, y, nl.ref_x, nl.ref_y, self.period, x.size) > 0.5 * nl.skin:
            nl.update(x, y, self.origin, self.period, force=True)
            self.stats["rebuilds"] += 1
        return nl.table, nl.counts
