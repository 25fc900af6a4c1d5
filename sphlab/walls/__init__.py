"""Wall models: how a fluid particle feels a wall's particles.

A wall model contributes one compiled function, ``project(cx, cy, nx, ny, prm) -> (cx, cy)``,
applied to each fluid-wall term of the velocity corrector (paper Eq. 4); (nx, ny) is the wall's
unit normal (see ``normal`` below) and ``prm`` the model's
:meth:`~sphlab.registry.Plugin.compiled_params` (a tuple of floats, or a named tuple read by
field; empty for the built-in models). Which walls are slip or no-slip is the scene's business,
not the wall model's.

Every wall model also has three parameters (:class:`WallParams`; a wall model with parameters
of its own subclasses it): the velocity a no-slip wall's particles carry in the viscous terms,
the density a wall particle has in the fluid-wall pair terms, and which normal (nx, ny) is:
the wall's at the fluid particle's foot point (:mod:`sphlab.walls.surface`) or the wall
particle's. docs/decisions.md says why the
defaults are what they are, with the measurements.
"""

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from ..registry import Params, Plugin


class WallParams(Params):
    # adami: ghost velocities, the fluid's velocity reflected about the wall's (Adami, Hu &
    # Adams 2012), which put the no-slip plane at the wall surface; wall_velocity: the wall
    # particles carry the wall's velocity itself (sphlab <= 0.2), which puts it near the first
    # wall row, half a spacing too deep (docs/results.md, "Walls at the surface").
    no_slip: Literal["adami", "wall_velocity"] = Field(
        "adami", description="no-slip wall velocity in viscous terms: adami ghosts or the wall's")
    # summation: the wall particle's own summation density (the paper's Eq. 4 read literally);
    # mirror: the fluid particle's (rho_b := rho_a, sphlab <= 0.2).
    wall_density: Literal["summation", "mirror"] = Field(
        "summation", description="a wall particle's density in pair terms: its own or the fluid's")
    # foot: the wall's normal at the fluid particle's foot point, from the wall particle's
    # normal and curvature (sphlab.walls.surface), central for a circular wall; particle: the
    # wall particle's own normal (sphlab <= 0.5), whose forces take angular momentum out of a
    # flow along a curved wall. The same on flat walls.
    normal: Literal["foot", "particle"] = Field(
        "foot", description="the wall normal a fluid-wall term is projected on: at the fluid "
                            "particle's foot point or the wall particle's own")


class WallModel(Plugin):
    family = "wall_model"
    Params = WallParams
    project: ClassVar = None  # numba dispatcher

    @property
    def own_density(self) -> bool:
        """True when wall particles enter the pair terms with their own summation density."""
        return self.params.wall_density == "summation"

    def viscous_velocities(self, st) -> tuple[np.ndarray, np.ndarray]:
        """Every particle's velocity as the viscous terms see it, at x(t) with the table there.

        Fluid particles and slip walls: their own (slip walls add no viscous term anyway).
        No-slip wall particles: the wall's velocity, or with ``no_slip: adami`` the ghost
        velocity 2 v_wall - (Shepard average of the fluid around the wall particle).
        """
        p = st.p
        if self.params.no_slip == "wall_velocity":
            return p.vx, p.vy
        gvx, gvy = st.ghost_vx, st.ghost_vy
        gvx[: st.nf] = p.vx[: st.nf]
        gvy[: st.nf] = p.vy[: st.nf]
        st.engine.ghost_velocities(gvx, gvy)
        return gvx, gvy
