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
def mean_flow_axes(x, y, vx, vy, m, rho, kind, noslip, table, counts, period, nf, radius,
                   eps2, use_prev, angle0, max_turn, theta):
    """Axes along the mean velocity over the disc of ``radius`` around each fluid particle."""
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
        ux, uy = su / sw, sv / sw
        set_axis(theta, a, ux * ux - uy * uy, 2.0 * ux * uy, eps2, use_prev, angle0, max_turn)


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
        p, prm, k = state.p, self.params, state.kernel
        mean_flow_axes(p.x, p.y, p.vx, p.vy, p.m, p.rho, p.kind, p.noslip,
                       state.nl.table, state.nl.counts, state.period, state.nf,
                       k.support * k.params.h,
                       prm.rest_speed2(state), *prm.rest(), p.theta)
