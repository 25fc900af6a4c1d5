"""Orientation along the local mean flow: the paper's "local mean flow direction" (Sec. 2.4).

The mean velocity around particle a is the Shepard-normalised kernel average

    v_bar_a = sum_b V_b w_ab v_b / sum_b V_b w_ab,   V_b = m_b / rho_b,

over a itself, its fluid neighbours and the particles of no-slip walls (which carry their
wall's velocity; slip-wall particles are at rest and would only dilute it). The weight w is
circular, the M4 spline over the disc of the kernel's circular support radius R = support * h
(the run's own kernel, made circular, for the M4 and elliptic kernels): the average must not
depend on the orientation it is about to set, and a fixed compiled weight keeps the loop in
numba's on-disk cache (a weight passed as an argument would recompile in every process).
A wall particle takes the fluid particle's density (the mirror of
:mod:`sphlab.schemes.passes`). The axis follows v_bar (mod pi) blended with the rest direction
as in :mod:`sphlab.orientation.velocity`.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from pydantic import Field

from ..kernels.m4 import m4_shape
from ..particles import velocity_partner_rho
from ..space import min_image
from . import Orientation
from .velocity import RestSpeedParams, TurnLimited, set_axis


@nb.njit(cache=True, parallel=True)
def mean_velocity(x, y, vx, vy, m, rho, kind, noslip, table, counts, period, nf, radius, ux, uy):
    """(ux, uy)[a]: the mean velocity over the disc of ``radius`` around each fluid particle."""
    s = 2.0 / radius  # M4 reaches zero at q = 2
    for a in nb.prange(nf):
        w0 = m[a] / rho[a] * m4_shape(0.0)
        sw, su, sv = w0, w0 * vx[a], w0 * vy[a]
        for k in range(counts[a]):
            b = table[a, k]
            rho_b = velocity_partner_rho(a, b, rho, kind, noslip)
            if rho_b < 0.0:
                continue
            rx = min_image(x[a] - x[b], period[0])
            ry = min_image(y[a] - y[b], period[1])
            w = m[b] / rho_b * m4_shape(s * np.sqrt(rx * rx + ry * ry))
            sw += w
            su += w * vx[b]
            sv += w * vy[b]
        ux[a] = su / sw
        uy[a] = sv / sw


@nb.njit(cache=True)
def axes_along(ux, uy, nf, eps2, use_prev, angle0, max_turn, theta):
    """Each fluid particle's axis along (ux, uy)[a], blended with the rest direction."""
    for a in range(nf):
        set_axis(theta, a, ux[a] * ux[a] - uy[a] * uy[a], 2.0 * ux[a] * uy[a], eps2, use_prev,
                 angle0, max_turn)


def mean_flow_of(state, passes: int = 1, start=None):
    """The fluid's mean velocities (ux, uy) as :class:`MeanFlowOrientation` averages them;
    ``passes`` > 1 averages the averages again (wall particles keep their own velocities).
    ``start``: the fluid's (ux, uy) after an earlier pass, averaged ``passes`` more times."""
    p, k, nf = state.p, state.kernel, state.nf
    vx, vy = p.vx, p.vy
    if start is not None:
        ux, uy = start
        vx, vy = np.concatenate([ux, p.vx[nf:]]), np.concatenate([uy, p.vy[nf:]])
    for _ in range(passes):
        ux, uy = np.empty(nf), np.empty(nf)
        mean_velocity(p.x, p.y, vx, vy, p.m, p.rho, p.kind, p.noslip, state.nl.table,
                      state.nl.counts, state.period, nf, k.support * k.params.h, ux, uy)
        vx, vy = np.concatenate([ux, p.vx[nf:]]), np.concatenate([uy, p.vy[nf:]])
    return ux, uy


class MeanFlowParams(RestSpeedParams):
    # As for ``velocity``: mean speeds below ~0.1 U count as rest (at 0.05 the Rayleigh fluid at
    # rest, f = 0.6, keeps a self-sustained velocity noise of ~0.03 U; at 0.1 it stays < 0.001 U).
    rest_speed: float = Field(0.1, gt=0, description="mean speed below which the axis rests (in "
                                                     "units of rest_speed_of)")


class MeanFlowOrientation(TurnLimited, Orientation):
    """Major axis along the kernel-weighted neighbourhood velocity, blended with the rest direction.

    At rest (the Rayleigh fluid before the plate starts) the mean velocity is 0 and the axis
    keeps its previous angle exactly (default; the scenes start at 0, along x), or turns to
    ``rest_angle_deg`` at ``max_turn_deg`` a step. The average smooths the corrector's
    particle-scale velocity noise, which the ``velocity`` strategy follows. Reads the neighbour
    list at x(t) and ``p.rho``.
    """

    name = "mean_flow"
    description = "major axis along the kernel-weighted local mean velocity (the paper's choice)"
    Params = MeanFlowParams
    needs_neighbors = True

    def update(self, state) -> None:
        prm = self.params
        ux, uy = mean_flow_of(state)
        axes_along(ux, uy, state.nf, prm.rest_speed2(state), *prm.rest(), state.p.theta)
