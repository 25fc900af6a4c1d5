"""The state a scheme advances: particles, the domain, kernel tensors and the neighbour list.

The assembled plugins sit here too, so that a scheme step reads as the paper's algorithm and
never needs to know which plugins it was given. Build one with :meth:`State.from_plugins`
(runs, ``sphlab bench``, ``sphlab.testing`` and the tests all do): it takes the neighbour
list's skin from the scheme and the plugins' compiled parameters from the plugins.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .engine.engine import Engine
from .kernels.tensor import fill_tensor, fill_tensor_each
from .loop_inputs import Kern, Props
from .neighbors import NeighborList
from .particles import Particles
from .registry import compiled_floats
from .schemes import DEFAULT_SKIN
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
    skin: float = DEFAULT_SKIN  # the list's skin, a length (scene units, like scene.dx)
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
    # the plugins' numbers for their compiled functions (Plugin.compiled_params)
    wall_prm: tuple = ()
    visc_prm: tuple = ()
    # per-particle fractions of the kernel's flattening, if a strategy sets them (flatten())
    flattening: np.ndarray = None
    _theta_seen: np.ndarray = None  # the orientations (and fractions) G was last filled from
    _flat_seen: np.ndarray = None

    @classmethod
    def from_plugins(cls, plugins: dict, particles=None, rng=None) -> "State":
        """The state for a run's plugins (family -> instance): the scene's particles built
        with ``rng`` (default: seed 0), or ``particles`` = (p, nf, domain) as given; the
        neighbour-list skin is the scheme's (:attr:`sphlab.schemes.Scheme.skin`)."""
        scene, kernel = plugins["scene"], plugins["kernel"]
        if particles is None:
            particles = scene.build(kernel, rng if rng is not None else np.random.default_rng(0))
        p, nf, domain = particles
        st = cls(p, nf, domain, kernel, plugins["viscosity"], plugins["wall_model"],
                 plugins["orientation"], scene, skin=plugins["scheme"].skin,
                 wall_prm=compiled_floats(plugins["wall_model"].compiled_params(plugins)),
                 visc_prm=compiled_floats(plugins["viscosity"].compiled_params(plugins)))
        return st

    def __post_init__(self):
        self.period = self.domain.period
        self.origin = self.domain.origin
        n = len(self.p)
        # the particles of walls that slide along themselves, at the places they were built
        self.held = [(w.index, self.p.x[w.index].copy(), self.p.y[w.index].copy())
                     for w in getattr(self.scene, "walls", ()) if not getattr(w, "moves", True)]
        self.g = tuple(np.zeros(n) for _ in range(4))
        self.sdet = np.zeros(n)
        self.ghost_vx, self.ghost_vy = np.zeros(n), np.zeros(n)
        self.iso = not self.kernel.anisotropic
        # zero curvature: every fluid-wall term takes the wall particle's own normal
        foot = self.wall_model.params.normal == "foot"
        self.wall_curv = self.p.curv if foot else np.zeros(n)
        # the engine's compiled loops with this run's kernel, wall model and viscosity bound in
        self.passes = engine_passes(self.kernel, self.wall_model, self.viscosity)
        # the same passes by the physics' names, so that a step need not spell out the geometry
        self.engine = Engine(self)
        self.nl = NeighborList(self.kernel.radius, self.skin, n_first=self.nf)
        self.nl.allocate(self.p.x, self.p.y, self.origin, self.period)
        self.update_tensor(force=True)

    @property
    def kern(self) -> Kern:
        """The kernel geometry the passes read: (sigma det G, G00, G01, G10, G11), a
        :class:`OneKern` when W(r; G_a) = W(r; G_b) for every pair (``iso``), so that one
        evaluation serves both: a circular kernel, or an elliptic one whose particles all share
        one G (a fixed orientation), where the mean of two equal kernels is that kernel.
        """
        return Kern.of(self.iso, self.sdet, *self.g)

    @property
    def props(self) -> Props:
        """The per-particle constants the passes read: (mass, wall normal x, y, kind, no-slip,
        wall curvature)."""
        p = self.p
        return Props(p.m, p.nx, p.ny, p.kind, p.noslip, self.wall_curv)

    def update_tensor(self, force: bool = False) -> None:
        """G from each particle's orientation, and the pair rows refined to the new supports
        (:meth:`NeighborList.refine`); a circular kernel's G never changes."""
        if not self.kernel.anisotropic and not force:
            return
        theta, flat = self.p.theta, self.flattening
        if (not force and np.array_equal(theta, self._theta_seen)
                and (flat is None or np.array_equal(flat, self._flat_seen))):
            return  # a fixed orientation: G and the refined rows stand (rebuilds refine anew)
        a, b = self.kernel.axes()
        if flat is None:
            fill_tensor(theta, a, b, *self.g)
            self.sdet[:] = self.kernel.sigma / (a * b)
        else:
            ai, bi = self.kernel.axes_of(flat)
            fill_tensor_each(theta, ai, bi, *self.g)
            self.sdet[:] = self.kernel.sigma / (ai * bi)
            self._flat_seen = flat.copy()
        if not self.kernel.anisotropic:
            return
        self._theta_seen = theta.copy()
        self.iso = all(bool((g == g[0]).all()) for g in self.g) if len(self.p) else True
        # the smallest scale any particle can have bounds |G d| <= |d| / scale for all of them
        self.nl.refine(*self.g, self.kernel.support, min(a, b))

    def flatten(self) -> np.ndarray:
        """The per-particle flattening fractions (0: circular, 1: the kernel as configured) that
        an orientation strategy which also sets how flat each kernel is writes
        (``Orientation.sets_flattening``); created at 1 on first use. The tensors follow at
        the next :meth:`update_tensor` (:meth:`sphlab.kernels.base.Kernel.axes_of`)."""
        if self.flattening is None:
            self.flattening = np.ones(len(self.p))
        return self.flattening

    def hold_walls(self, x, y) -> None:
        """Put the particles of the walls that slide along themselves (``Wall.moves`` False)
        back at their places in positions (x, y) of every particle: a scheme calls it after each
        move of the wall particles, so that they carry their wall's velocity and stay put."""
        for index, x0, y0 in self.held:
            x[index] = x0
            y[index] = y0

    def neighbors_at(self, x, y):
        """The neighbour table for positions (x, y), rebuilt when the list says it must be
        (:meth:`NeighborList.update`: a particle moved more than its rebuild shift)."""
        nl = self.nl
        if nl.update(x, y, self.origin, self.period):
            self.stats["rebuilds"] += 1
        return nl.table, nl.counts

