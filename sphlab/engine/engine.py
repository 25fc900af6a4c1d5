"""The engine's passes named after the physics they compute, with the run's geometry bound.

A scheme's step reads ``st.engine.pressure_force(xs, ys, pt, C, dvx, dvy)`` where it would spell
out the compiled pass with its thirteen arguments (the kernel geometry, the neighbour rows, the
period, the particle constants, the wall model's and the viscosity operator's numbers): those
are the state's, at the time of the call (the rows after the last rebuild, the tensors after the
last orientation update). Outputs are the caller's arrays, written in place. The compiled
passes behind each method are :func:`sphlab.specialize.engine_passes`'s (``st.passes``), and a
scheme with loops of its own still calls them directly.
"""

from __future__ import annotations

import numpy as np


class Engine:
    """The summation density, pressure force, viscous acceleration, continuity rate, ghost
    velocities and operator moment of one run's state (:class:`sphlab.state.State`)."""

    def __init__(self, st) -> None:
        self.st = st

    def summation_density(self, x, y, n: int | None = None) -> None:
        """Eq. 1 at positions (x, y), rho_a = sum_b m_b W_ab (self term included), into
        st.p.rho for the particles a < n (default: all, walls included)."""
        st = self.st
        st.passes.density_pass(st.kernel.shape(0.0), st.kern, st.nl.rows, x, y, st.period,
                               st.p.m, len(st.p) if n is None else n, st.p.rho)

    def wall_density(self) -> None:
        """Eq. 1 for the wall particles alone, at their current positions, into st.p.rho."""
        st, p = self.st, self.st.p
        st.passes.density_range(st.kernel.shape(0.0), st.kern, st.nl.rows, p.x, p.y, st.period,
                                p.m, st.nf, len(p), p.rho)

    def pressure_force(self, x, y, pt, c: float, out_x, out_y) -> None:
        """out_a = -c sum_b m_b (pt_a + pt_b) grad_a W_ab for the fluid, pt = p / rho^2 (walls
        through the wall model: its own pt_b or the mirror, projected)."""
        st = self.st
        st.passes.pressure_pass(st.kern, st.nl.rows, x, y, st.period, st.props, pt, st.nf, c,
                                st.wall_model.own_density, st.wall_prm, out_x, out_y)

    def viscous_acceleration(self, vx, vy, out_x, out_y) -> None:
        """The viscosity operator's acceleration of the fluid at the current positions and
        densities, with (vx, vy) the velocities it sees (a wall model's ghosts included)."""
        st, p = self.st, self.st.p
        st.passes.viscosity_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, vx, vy,
                                 p.rho, st.nf, st.wall_model.own_density, st.visc_prm,
                                 out_x, out_y)

    def continuity_rate(self, x, y, dhc: float, eta2: float, out) -> None:
        """d rho_a / dt = sum_b m_b (v_a - v_b) . grad_a W_ab at (x, y), with delta-SPH's
        diffusion of strength dhc = delta h c (0: none), for the fluid."""
        st, p = self.st, self.st.p
        st.passes.continuity_pass(st.kern, st.nl.rows, x, y, st.period, st.props, p.vx, p.vy,
                                  p.rho, st.nf, dhc, eta2, st.wall_prm, out)

    def ghost_velocities(self, out_x, out_y) -> None:
        """The wall particles' ghost velocities, 2 v_w minus the fluid's Shepard mean
        (Adami, Hu & Adams 2012), into out_x, out_y (wall entries only)."""
        st, p = self.st, self.st.p
        st.passes.ghost_velocity_pass(st.kern, st.nl.rows, p.x, p.y, st.period, p.vx, p.vy,
                                      st.nf, len(p), out_x, out_y)

    def operator_moment(self, sx, sy, ex, ey) -> np.ndarray:
        """The viscosity operator's second moment per fluid particle, shear direction s, flow
        direction e (1 where the operator is exact for that quadratic)."""
        st, p = self.st, self.st.p
        out = np.zeros(st.nf)
        st.passes.moment_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho, st.nf,
                              st.wall_model.own_density, st.visc_prm, sx, sy, ex, ey, out)
        return out
