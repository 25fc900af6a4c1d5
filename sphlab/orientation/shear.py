"""Orientation from the local velocity-gradient tensor L = grad v: no knowledge of the flow needed.

L_a is the renormalised SPH gradient (exact for any linear velocity field, also near walls and
in a disordered neighbourhood):

    A = sum_b V_b (v_b - v_a) (x) grad_a w_ab,   M = -sum_b V_b r_ab (x) grad_a w_ab,   L = A M^-1,

with V_b = m_b / rho_b, over fluid neighbours and no-slip wall particles (which carry the wall's
velocity; slip walls are skipped as in the viscous pass). The weight is circular: the M4 spline
over the disc of the kernel's circular support radius R = support * h (constant factors cancel in
A M^-1; a fixed compiled weight keeps the loop in numba's on-disk cache). Two axes can be read
from L (``axis``):

* ``slip`` (default): the principal eigenvector of L L^T, the direction in which neighbouring
  material slides past the particle (L d for all offsets d). In a planar shear
  L = gamma t (x) n it is t, the streamwise direction, for either sign of gamma: u = (gamma y, 0)
  gives theta = 0. It ignores the velocity itself, so it is the same where the velocity is ~0 or
  changes sign, as long as the fluid shears. An irrotational flow (the annulus's free vortex:
  L symmetric with eigenvalues +-k) has L L^T = k^2 I and no slip direction: there the axis
  stays at the rest direction.
* ``stretch``: the eigenvector of the largest eigenvalue of the strain rate (L + L^T) / 2, the
  principal stretching direction: +45 degrees for u = (gamma y, 0) with gamma > 0, -45 for
  gamma < 0 (it flips where the shear changes sign).

The measured axis is blended with the rest direction at strength ``rest_rate`` (a velocity
difference across h) as in :mod:`sphlab.orientation.velocity`: where L vanishes (fluid at rest,
uniform flow, a particle without enough neighbours for M^-1) the axis is the rest direction.
"""

from __future__ import annotations

from typing import Literal

import numba as nb
import numpy as np
from pydantic import Field

from ..kernels.m4 import m4_dshape
from ..particles import velocity_partner_rho
from ..space import min_image
from . import Orientation
from .velocity import RestParams, TurnLimited, set_axis


@nb.njit(cache=True, inline="always")
def velocity_gradient(a, x, y, vx, vy, m, rho, kind, noslip, table, counts, period, s):
    """(L00, L01, L10, L11), L_ij = d v_i / d x_j at particle a; zero where M is singular.

    The weight is the M4 spline of q = s |r| (s = 2 / R: zero beyond the radius R).
    """
    a00 = a01 = a10 = a11 = 0.0
    m00 = m01 = m10 = m11 = 0.0
    for k in range(counts[a]):
        b = table[a, k]
        rho_b = velocity_partner_rho(a, b, rho, kind, noslip)
        if rho_b < 0.0:
            continue
        rx = min_image(x[a] - x[b], period[0])
        ry = min_image(y[a] - y[b], period[1])
        q = s * np.sqrt(rx * rx + ry * ry)
        if q <= 0.0:
            continue
        c = m[b] / rho_b * m4_dshape(q) / q  # grad_a w_ab = c r_ab (up to a positive constant)
        dvx, dvy = vx[b] - vx[a], vy[b] - vy[a]
        a00 += c * dvx * rx
        a01 += c * dvx * ry
        a10 += c * dvy * rx
        a11 += c * dvy * ry
        m00 -= c * rx * rx
        m01 -= c * rx * ry
        m11 -= c * ry * ry
    m10 = m01
    det = m00 * m11 - m01 * m10
    if not det > 1e-12 * (m00 + m11) ** 2:  # fewer than two independent neighbour directions
        return 0.0, 0.0, 0.0, 0.0
    i00, i01, i10, i11 = m11 / det, -m01 / det, -m10 / det, m00 / det
    return (a00 * i00 + a01 * i10, a00 * i01 + a01 * i11,
            a10 * i00 + a11 * i10, a10 * i01 + a11 * i11)


@nb.njit(cache=True, parallel=True)
def shear_axes(x, y, vx, vy, m, rho, kind, noslip, table, counts, period, nf, radius, h,
               stretch, eps2, use_prev, angle0, max_turn, theta):
    """Axes from the velocity gradient over the disc of ``radius``; h scales rates to speeds."""
    h2 = h * h
    s = 2.0 / radius
    for a in nb.prange(nf):
        l00, l01, l10, l11 = velocity_gradient(a, x, y, vx, vy, m, rho, kind, noslip,
                                               table, counts, period, s)
        if stretch:  # strain rate S: (S00 - S11, 2 S01), strength lambda_1 - lambda_2 (times h)
            c2, s2 = l00 - l11, l01 + l10
            mag = np.sqrt(c2 * c2 + s2 * s2)
            c2, s2 = h2 * mag * c2, h2 * mag * s2  # scaled to (lambda_1 - lambda_2)^2 h^2
        else:  # L L^T: its doubled-angle form has strength sigma_1^2 - sigma_2^2 (times h^2)
            c2 = h2 * (l00 * l00 + l01 * l01 - l10 * l10 - l11 * l11)
            s2 = h2 * 2.0 * (l00 * l10 + l01 * l11)
        set_axis(theta, a, c2, s2, eps2, use_prev, angle0, max_turn)


@nb.njit(cache=True, parallel=True)
def slip_tensors(x, y, vx, vy, m, rho, kind, noslip, table, counts, period, nf, radius, h,
                 c2, s2):
    """(c2, s2)[a]: the doubled-angle form of h^2 L L^T at each fluid particle (its slip
    direction, strength (sigma_1^2 - sigma_2^2) h^2, a squared speed), L the gradient of (vx, vy)
    over the disc of ``radius``."""
    h2 = h * h
    s = 2.0 / radius
    for a in nb.prange(nf):
        l00, l01, l10, l11 = velocity_gradient(a, x, y, vx, vy, m, rho, kind, noslip,
                                               table, counts, period, s)
        c2[a] = h2 * (l00 * l00 + l01 * l01 - l10 * l10 - l11 * l11)
        s2[a] = h2 * 2.0 * (l00 * l10 + l01 * l11)


class ShearParams(RestParams):
    # slip lies along the flow in any shear flow (the paper's intent: major axes along the
    # layers that slide); stretch, 45 degrees off it, is there to compare against.
    axis: Literal["slip", "stretch"] = Field(
        "slip", description="slip: streamwise direction of the shear; stretch: strain-rate axis")
    # A velocity difference across h below ~0.1 U counts as rest, as ``rest_speed`` does for the
    # velocity strategies: at 0.01 or 0.05 the gradient of the corrector's noise (Rayleigh fluid
    # at rest, f = 0.6) keeps turning the axes and the noise sustains itself at ~0.03 U.
    rest_rate: float = Field(0.1, gt=0, description="h |grad v| (in U) below which the axis rests")


class ShearOrientation(TurnLimited, Orientation):
    """Major axis from the local velocity gradient (``slip``: the streamwise direction of shear).

    At rest (L = 0: the Rayleigh fluid before the plate starts, or any uniform flow) the axis
    keeps its previous angle exactly (default; the scenes start at 0, along x), or turns to
    ``rest_angle_deg`` at ``max_turn_deg`` a step. It needs no flow direction and is blind to
    the velocity's sign.
    """

    name = "shear"
    description = "major axis from the velocity-gradient tensor (streamwise shear direction)"
    Params = ShearParams
    needs_neighbors = True

    def update(self, state) -> None:
        p, prm, k = state.p, self.params, state.kernel
        shear_axes(p.x, p.y, p.vx, p.vy, p.m, p.rho, p.kind, p.noslip,
                   state.nl.table, state.nl.counts, state.period, state.nf,
                   k.support * k.params.h, k.params.h,
                   prm.axis == "stretch", prm.rest_rate ** 2, *prm.rest(), p.theta)
