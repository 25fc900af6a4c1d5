"""The engine's viscous loops: the viscosity operator's ``pair`` summed over a particle's
neighbours, for its acceleration and for its own second moment. A template, never imported
itself, bound by :func:`sphlab.specialize.engine_passes` beside sphlab/schemes/passes.py.

Apart from the other passes because only these call ``pair``: a template binds only the plugin
functions it names (:func:`sphlab.specialize.passes_for`), so runs that differ in their
viscosity operator alone share every other compiled loop and compile only these.
"""

from __future__ import annotations

import numba as nb

from sphlab.particles import velocity_partner_rho

if __name__ == "sphlab.schemes.viscous_passes":
    raise ImportError("sphlab/schemes/viscous_passes.py is a template of the engine's loops, with "
                      "no plugins bound; get the loops from sphlab.specialize.engine_passes()")


# --- plugin bindings: sphlab.specialize writes a copy of this module with these lines replaced
# --- end of plugin bindings
# (then sphlab/schemes/prelude.py: FAST, pair_w, pair_geometry, wall_term, and the engine's
# gather, gather_fluid, gather_row, pair_term)


@nb.njit(cache=True, inline="always", fastmath=FAST)
def kernel_coordinates(kern, a, b, rx, ry):
    """qa2 = |G_a r|^2 and qb2 = |G_b r|^2: the pair's squared kernel coordinates in both
    particles' frames (what a viscosity operator's ``pair`` is given)."""
    g00, g01, g10, g11 = kern.g00, kern.g01, kern.g10, kern.g11
    ua = g00[a] * rx + g01[a] * ry
    va = g10[a] * rx + g11[a] * ry
    ub = g00[b] * rx + g01[b] * ry
    vb = g10[b] * rx + g11[b] * ry
    return ua * ua + va * va, ub * ub + vb * vb


@nb.njit(cache=True, inline="always", fastmath=FAST)
def viscous_pair(kern, a, b, rho_b, x, y, period, vx, vy, m, rho, vprm):
    """The viscosity operator's ``pair`` for (a, b), given the kernel coordinates
    qa2 = |G_a r|^2 and qb2 = |G_b r|^2 of the pair in both particles' frames."""
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    qa2, qb2 = kernel_coordinates(kern, a, b, rx, ry)
    return pair(rx, ry, vx[a] - vx[b], vy[a] - vy[b], gx, gy, rho[a], rho_b, m[b], qa2, qb2,
                vprm)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def viscosity_pass(kern, rows, x, y, period, props, vx, vy, rho, nf, wall_own, vprm, ax, ay):
    """The viscous acceleration of fluid particles a < nf from the viscosity operator's ``pair``.

    Fluid-fluid pairs (the first ``first[a]`` of a row) and fluid-wall pairs of no-slip walls,
    whose particles' (vx, vy) are what the wall model gives the viscous terms (the wall's
    velocity, or a ghost velocity: WallModel.viscous_velocities) and whose density is their
    own (``wall_own``) or the mirror rho_a; slip walls exchange no tangential momentum, so
    their particles add nothing.
    """
    for a in nb.prange(nf):
        ax[a], ay[a] = gather(viscous_fluid, viscous_wall, (0.0, 0.0), a, rows,
                              (kern, x, y, period, props, vx, vy, rho, wall_own, vprm))


@pair_term
def viscous_fluid(a, b, k, args):
    kern, x, y, period, props, vx, vy, rho, _, vprm = args
    return viscous_pair(kern, a, b, rho[b], x, y, period, vx, vy, props.m, rho, vprm)


@pair_term
def viscous_wall(a, b, k, args):
    kern, x, y, period, props, vx, vy, rho, wall_own, vprm = args
    rho_b = velocity_partner_rho(a, b, rho, props.kind, props.noslip)
    # a slip wall's particle (rho_b < 0) adds nothing: a select, so the loop vectorises
    skip = rho_b < 0.0
    rho_b = rho[b] if wall_own else rho_b
    tx, ty = viscous_pair(kern, a, b, rho[a] if skip else rho_b, x, y, period, vx, vy, props.m,
                          rho, vprm)
    return 0.0 if skip else tx, 0.0 if skip else ty


@nb.njit(cache=True, inline="always", fastmath=FAST)
def moment_pair(kern, a, b, rho_b, x, y, period, m, rho, sx, sy, ex, ey, vprm):
    """The operator's ``pair`` on the quadratic q(r) = ((r - r_a) . s)^2 / 2 e centred at a
    (q_a = 0, so dv = -(r_ab . s)^2 / 2 e), projected on e: a's share of its second moment."""
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    qa2, qb2 = kernel_coordinates(kern, a, b, rx, ry)
    rs = rx * sx[a] + ry * sy[a]
    q = -0.5 * rs * rs
    tx, ty = pair(rx, ry, q * ex[a], q * ey[a], gx, gy, rho[a], rho_b, m[b], qa2, qb2, vprm)
    return tx * ex[a] + ty * ey[a]


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def moment_pass(kern, rows, x, y, period, props, rho, nf, wall_own, vprm, sx, sy, ex, ey, out):
    """The viscosity operator's discrete second moment at each fluid particle a < nf: the
    operator applied to the quadratic whose Laplacian is exactly e (the shear direction s,
    the flow direction e: unit vectors per particle), over nu, so that it is 1 where the
    operator is exact for that field. The same pairs as :func:`viscosity_pass`; a no-slip
    wall particle carries the quadratic at its own position (the operator's own moment, not
    what a ghost extrapolation gives it), a slip wall's adds nothing.
    """
    for a in nb.prange(nf):
        s = gather(moment_fluid, moment_wall, (0.0,), a, rows,
                   (kern, x, y, period, props, rho, wall_own, vprm, sx, sy, ex, ey))[0]
        out[a] = s / vprm[0]


@pair_term
def moment_fluid(a, b, k, args):
    kern, x, y, period, props, rho, _, vprm, sx, sy, ex, ey = args
    return (moment_pair(kern, a, b, rho[b], x, y, period, props.m, rho, sx, sy, ex, ey, vprm),)


@pair_term
def moment_wall(a, b, k, args):
    kern, x, y, period, props, rho, wall_own, vprm, sx, sy, ex, ey = args
    rho_b = velocity_partner_rho(a, b, rho, props.kind, props.noslip)
    skip = rho_b < 0.0
    rho_b = rho[b] if wall_own else rho_b
    t = moment_pair(kern, a, b, rho[a] if skip else rho_b, x, y, period, props.m, rho, sx, sy,
                    ex, ey, vprm)
    return (0.0 if skip else t,)
