"""The periodic strip between two plane walls that three of the paper's cases share.

Fluid fills 0 <= y <= H, periodic in x over ``length``; wall particles sit in rows below y = 0
and above y = H, half a spacing from the wall surface, as many rows as the kernel's support needs.
The wall surface (y = 0, y = H) is the plane halfway between the wall row and the first fluid row.

A scene that sets ``boostable`` takes ``scene.frame_velocity`` Uf (a Galilean boost along x):
both walls move at Uf on top of their own velocity (their particles drift with it and wrap
around the periodic length; the plane walls' normals do not change), and the profile is the
velocity in the frame moving at Uf (vx - Uf), so the measures read in that frame too. The
scene's ``initial_velocity`` adds Uf to the fluid.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ..diagnostics.profiles import bin_edges, bin_profile
from ..particles import WALL, Particles
from ..space import Domain
from .base import Scene, SceneParams, Wall, periodic_length_problems, square_lattice


class ChannelParams(SceneParams):
    # Periodic length in x: the smallest that leaves the measured result unchanged
    # (studies/scene_size.yaml); the kernel support must fit twice into it.
    length: float = Field(20.0, gt=0, description="periodic length in x")
    # Channel height: 37.68, where the paper's parabola vanishes (its height is not printed).
    height: float = Field(37.68, gt=0, description="distance between the wall surfaces")


class ChannelScene(Scene):
    Params = ChannelParams
    bottom_noslip: bool = False
    top_noslip: bool = False
    bottom_velocity = None  # the bottom wall's velocity(t0, t1), a method; None: at rest

    def _grid(self):
        prm = self.params
        nx = max(int(round(prm.length / prm.dx)), 1)
        ny = max(int(round(prm.height / prm.dx)), 1)
        return nx, ny, prm.length / nx, prm.height / ny

    def check(self, plugins: dict) -> list[str]:
        """The periodic length must hold the neighbour search twice: the minimum image of
        sphlab.space finds one image of each neighbour only if length >= 2 (radius + skin)."""
        return periodic_length_problems(self.params.length, plugins, "periodic length")

    def lattice_spacing(self) -> tuple[float, float]:
        return self._grid()[2:]

    def build(self, kernel, rng):
        prm = self.params
        nx, ny, dx, dy = self._grid()
        H, L = prm.height, prm.length
        fx, fy = square_lattice(0.0, L, nx, 0.0, H, ny)
        fx += rng.uniform(-prm.jitter, prm.jitter, fx.size) * dx
        fy += rng.uniform(-prm.jitter, prm.jitter, fy.size) * dy
        rows = int(np.ceil(kernel.radius / dy))
        bx, by = square_lattice(0.0, L, nx, -rows * dy, 0.0, rows)
        tx, ty = square_lattice(0.0, L, nx, H, H + rows * dy, rows)
        fluid = Particles.allocate(fx.size)
        fluid.x[:], fluid.y[:] = fx, fy
        walls = Particles.allocate(bx.size + tx.size)
        walls.x[:] = np.concatenate([bx, tx])
        walls.y[:] = np.concatenate([by, ty])
        walls.kind[:] = WALL
        walls.theta[:] = 0.0  # kernel axes along the plane walls (the tangent)
        nb = bx.size
        walls.ny[:nb], walls.ny[nb:] = 1.0, -1.0
        walls.noslip[:nb], walls.noslip[nb:] = int(self.bottom_noslip), int(self.top_noslip)
        p = Particles.concat(fluid, walls)
        p.m[:] = dx * dy
        p.rho[:] = 1.0
        nf, n = fluid.x.size, len(p)
        self.walls = (Wall("bottom", slice(nf, nf + nb), self.bottom_noslip,
                           self._in_frame(self.bottom_velocity)),
                      Wall("top", slice(nf + nb, n), self.top_noslip, self._in_frame(None)))
        domain = Domain((0.0, -rows * dy), (L, H + rows * dy), (True, False))
        return p, nf, domain

    def _in_frame(self, velocity):
        """A wall's velocity(t0, t1) with the frame's velocity added (``scene.frame_velocity``);
        unchanged (None: at rest) when the frame is at rest."""
        ux, uy = self.frame()
        if ux == 0.0 and uy == 0.0:
            return velocity
        if velocity is None:
            return lambda t0, t1: (ux, uy)

        def moving(t0, t1):
            vx, vy = velocity(t0, t1)
            return vx + ux, vy + uy
        return moving

    def streamline_angle(self, x, y):
        """The channels' flows run along x."""
        return np.zeros(np.shape(x))

    def profile(self, st):
        """Bin centres and the binned vx - Uf: the streamwise velocity in the flow's frame."""
        return self.planes(st, st.p.vx[: st.nf] - self.frame()[0])

    def planes(self, st, values):
        nf = st.nf
        edges = bin_edges(0.0, self.params.height, self._grid()[3])
        centers, mean, _ = bin_profile(st.p.y[:nf], values, edges)
        return centers, mean

    def escaped(self, st) -> int:
        """Fluid particles past the first wall-particle row (half a spacing beyond the wall
        surface): a flattened kernel lets the first fluid layer graze the surface itself."""
        y, half = st.p.y[: st.nf], 0.5 * self._grid()[3]
        return int(np.count_nonzero((y < -half) | (y > self.params.height + half)))
