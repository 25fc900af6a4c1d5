"""The pair loops of the transport-velocity schemes (edac, tvf): a template, never imported itself.

Like the engine's own loops (sphlab/schemes/passes.py), this file is read as text by
:func:`sphlab.specialize.passes_for`, which writes a copy with the run's kernel, wall model and
viscosity functions bound in the block below, so that numba inlines them and caches the loops
on disk. The loops take the same read-only tuples as the engine's (``kern``, ``rows``,
``props``: :mod:`sphlab.state`), write only separate output arrays, and each row writes only its
own outputs (a gather): no race in a ``prange`` loop, the same bits with any thread count
(docs/determinism.md). The physics and its references are in sphlab/schemes/transport.py.

Notation: V_a = m_a / rho_a (particle volume), grad W = grad_a W_ab, r = r_a - r_b,
v_ab = v_a - v_b, and ~ marks the transport velocity. Fluid-wall terms take the wall particle's
own density and pressure (``wall_own``) or the fluid particle's (the mirror), and pass through
the wall model's ``project`` with the wall's normal at the fluid particle, as in the engine's
passes.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from sphlab.space import displacement

if __name__ == "sphlab.schemes.transport_loops":
    raise ImportError("sphlab/schemes/transport_loops.py is a template with no plugins bound; "
                      "get its loops from sphlab.schemes.transport.transport_loops()")


# --- plugin bindings: sphlab.specialize writes a copy of this module with these lines replaced
# --- end of plugin bindings
# (then sphlab/schemes/prelude.py: FAST, pair_w, pair_geometry, wall_term, and the engine's
# gather, gather_fluid, gather_row, pair_term)


@nb.njit(cache=True, inline="always", fastmath=FAST)
def stress_dot(vxa, vya, dua, dva, rho_a, vxb, vyb, dub, dvb, rho_b, gx, gy):
    """(1/2) (A_a + A_b) . grad W with A = rho v (v~ - v)^T: (A . g)_i = rho v_i (v~ - v) . g."""
    sa = rho_a * (dua * gx + dva * gy)
    sb = rho_b * (dub * gx + dvb * gy)
    return 0.5 * (vxa * sa + vxb * sb), 0.5 * (vya * sa + vyb * sb)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def momentum_pass(kern, rows, x, y, period, props, rho, pr, pavg, vel, nf, wall_own, wprm,
                  stress, ax, ay, bx, by):
    """The transport-velocity momentum equation without viscosity, and the background-pressure
    acceleration of the transport velocity, for fluid particles a < nf, in one loop (they share
    each pair's geometry and weight):

        a_a = 1/m_a sum_b (V_a^2 + V_b^2) [-(p~_ab - pavg_a) grad W + (A_a + A_b)/2 . grad W],
        b_a = -(p_b / m_a) sum_b (V_a^2 + V_b^2) grad W,
        p~_ab = (rho_b p_a + rho_a p_b) / (rho_a + rho_b),   A = rho v (v~ - v)^T

    (Adami, Hu & Adams 2013, Eq. 8 and 13; Ramachandran & Puri 2019, for internal flows).
    ``vel`` = (vx, vy, tvx, tvy). ``pavg`` is 0, or each particle's neighbourhood mean pressure
    (EDAC's subtraction, after Basa, Quinlan & Lastiwka 2009). Wall particles carry no
    transport correction (v~ = v): they add the pressure term only. b is zero on a uniform
    lattice and pushes particles from crowded to sparse places.

    ``stress`` = (conservative, p_b). ``conservative``: the stress term above (pair terms,
    momentum conserved), or else its Galilean-invariant part
    a_a += sum_b V_b (v_b - v_a) ((v~_a - v_a) . grad W), zero for a uniform v on any
    arrangement (sphlab/schemes/transport.py, "stress").
    """
    m = props.m
    conservative, pb = stress
    for a in nb.prange(nf):
        sx, sy, qx, qy, cx, cy = gather(
            momentum_fluid, momentum_wall, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), a, rows,
            (kern, x, y, period, props, rho, pr, pavg, vel, wall_own, wprm, conservative))
        ax[a] = sx / m[a] + qx
        ay[a] = sy / m[a] + qy
        bx[a] = -pb * cx / m[a]
        by[a] = -pb * cy / m[a]


@pair_term(inline=True)
def momentum_fluid(a, b, k, args):
    kern, x, y, period, props, rho, pr, pavg, vel, _, _, conservative = args
    vx, vy, tvx, tvy = vel
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    ra, rb = rho[a], rho[b]
    va, vb = props.m[a] / ra, props.m[b] / rb
    w = va * va + vb * vb
    pab = (rb * pr[a] + ra * pr[b]) / (ra + rb) - pavg[a]
    dua, dva = tvx[a] - vx[a], tvy[a] - vy[a]
    if conservative:
        tx, ty = stress_dot(vx[a], vy[a], dua, dva, ra, vx[b], vy[b], tvx[b] - vx[b],
                            tvy[b] - vy[b], rb, gx, gy)
        return w * (tx - pab * gx), w * (ty - pab * gy), 0.0, 0.0, w * gx, w * gy
    dg = vb * (dua * gx + dva * gy)
    return (-(w * pab * gx), -(w * pab * gy), dg * (vx[b] - vx[a]), dg * (vy[b] - vy[a]),
            w * gx, w * gy)


@pair_term(inline=True)
def momentum_wall(a, b, k, args):
    """The pressure term alone: wall particles carry no transport correction."""
    kern, x, y, period, props, rho, pr, pavg, _, wall_own, wprm, _ = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    ra = rho[a]
    rb = rho[b] if wall_own else ra
    va, vb = props.m[a] / ra, props.m[b] / rb
    w = va * va + vb * vb
    pab = (rb * pr[a] + ra * (pr[b] if wall_own else pr[a])) / (ra + rb) - pavg[a]
    c = -w * pab
    fx, fy = wall_term(props, b, rx, ry, c * gx, c * gy, wprm)
    ux, uy = wall_term(props, b, rx, ry, w * gx, w * gy, wprm)
    return fx, fy, 0.0, 0.0, ux, uy


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def edac_pressure_pass(kern, rows, x, y, period, props, rho, pr, vx, vy, nf, coef, wall_own,
                       wprm, dp):
    """EDAC's pressure evolution, dp/dt = -rho c^2 div v + nu_e lap p, for fluid a < nf
    (Ramachandran & Puri 2019, their Eq. 10 in SPH form):

        dp_a/dt = rho_a c^2 sum_b (m_b / rho_b) v_ab . grad W
                  + nu_e / m_a sum_b (V_a^2 + V_b^2) eta_ab (p_a - p_b) r . grad W / (r^2 + eps),
        eta_ab = 2 rho_a rho_b / (rho_a + rho_b).

    ``coef`` = (c^2, nu_e, eps). A wall particle's velocity is its wall's; its pressure is its
    own (extrapolated from the fluid, :func:`wall_pressure_pass`) or the mirror p_a.
    """
    c2, nu_e, eps = coef
    for a in nb.prange(nf):
        s, d = gather(edac_fluid, edac_wall, (0.0, 0.0), a, rows,
                      (kern, x, y, period, props, rho, pr, vx, vy, eps, wall_own, wprm))
        dp[a] = rho[a] * c2 * s + nu_e * d / props.m[a]


@nb.njit(cache=True, inline="always", fastmath=FAST)
def edac_pair(a, b, rx, ry, gx, gy, rb, pb, args):
    """The divergence and the pressure-diffusion terms of (a, b), with b's density and
    pressure as given (a wall particle's own or the mirror's)."""
    _, _, _, _, props, rho, pr, vx, vy, eps, _, _ = args
    ra = rho[a]
    va, vb = props.m[a] / ra, props.m[b] / rb
    eta = 2.0 * ra * rb / (ra + rb)
    return (vb * ((vx[a] - vx[b]) * gx + (vy[a] - vy[b]) * gy),
            (va * va + vb * vb) * eta * (pr[a] - pb) * (rx * gx + ry * gy)
            / (rx * rx + ry * ry + eps))


@pair_term(inline=True)
def edac_fluid(a, b, k, args):
    kern, x, y, period, _, rho, pr, _, _, _, _, _ = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    return edac_pair(a, b, rx, ry, gx, gy, rho[b], pr[b], args)


@pair_term(inline=True)
def edac_wall(a, b, k, args):
    """A wall particle's velocity is its wall's; its gradient goes through ``project``."""
    kern, x, y, period, props, rho, pr, _, _, _, wall_own, wprm = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    px, py = wall_term(props, b, rx, ry, gx, gy, wprm)
    return edac_pair(a, b, rx, ry, px, py, rho[b] if wall_own else rho[a],
                     pr[b] if wall_own else pr[a], args)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def wall_pressure_pass(kern, rows, x, y, period, rho, vel, nrm, pr, nf, n, out):
    """Wall particles' pressure nf <= w < n extrapolated from the fluid (Adami, Hu & Adams, JCP
    231, 2012, Eq. 27, with the fluid's acceleration where they write the wall's):

        p_w = sum_f W_wf (p_f + rho_f (g_f - a_f) . r_wf) / sum_f W_wf,   r_wf = r_w - r_f,

    the normal momentum balance dp/dn = rho (g - a) . n carried from each fluid particle f to
    the wall particle. g_f is the scene's body force on f (its predictor terms: the annulus's
    centripetal term), a_f the acceleration of f sliding along the wall, kappa v_t^2 towards the
    centre of curvature (kappa the signed curvature of the wall's parallel curve through f, from
    the wall particle's kappa_w, v_t the part of v_f along the wall at f's foot point, as in
    :func:`sphlab.walls.surface.wall_normal`; the walls are at rest): on a
    flat wall without a body force, Shepard's zero gradient. 0 without fluid in the support.
    ``vel`` = (vx, vy, gx, gy), g of the fluid only; ``nrm`` = (nx, ny, curv); ``out`` may be
    ``pr`` itself: walls read fluid values only."""
    for w in nb.prange(nf, n):
        sw, sp = gather_fluid(wall_pressure_term, (0.0, 0.0), w, rows,
                              (kern, x, y, period, rho, vel, nrm, pr))
        out[w] = sp / sw if sw > 0.0 else 0.0


@pair_term
def wall_pressure_term(w, b, k, args):
    """(W_wb, W_wb (p_b + rho_b (g_b - a_b) . r_wb)) for a fluid particle b of w's row."""
    kern, x, y, period, rho, vel, nrm, pr = args
    vx, vy, gx, gy = vel
    nx, ny, curv = nrm
    rx, ry = displacement(x[w], y[w], x[b], y[b], period)
    ww = pair_w(kern, w, b, rx, ry)
    # the normal n_f at b's foot point and the curvature kappa_f of the wall's parallel curve
    # through b (1 / R_f on a circle): as wall_normal, whose |n_w - kappa d| is R_f / R_w there
    ux = nx[w] + curv[w] * rx
    uy = ny[w] + curv[w] * ry
    sn = 1.0 / np.sqrt(ux * ux + uy * uy)
    fx, fy = ux * sn, uy * sn
    vn = vx[b] * fx + vy[b] * fy
    kv = curv[w] * sn * (vx[b] * vx[b] + vy[b] * vy[b] - vn * vn)  # a_f = kv n_f
    return ww, ww * (pr[b] + rho[b] * ((gx[b] - kv * fx) * rx + (gy[b] - kv * fy) * ry))


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def average_pressure_pass(kern, rows, x, y, period, pr, nf, wall_own, out):
    """Each fluid particle's mean pressure over itself and the neighbours inside its kernel's
    support (W_ab > 0; the table also lists the skin's), walls as their own or the mirror p_a."""
    for a in nb.prange(nf):
        s, c = gather(inside_fluid, inside_wall, (pr[a], 1.0), a, rows,
                      (kern, x, y, period, pr, wall_own))
        out[a] = s / c


@nb.njit(cache=True, inline="always", fastmath=FAST)
def inside(a, b, pb, args):
    """(p_b, 1) for a neighbour inside a's support, else (0, 0)."""
    kern, x, y, period, _, _ = args
    rx, ry = displacement(x[a], y[a], x[b], y[b], period)
    w = pair_w(kern, a, b, rx, ry) > 0.0
    return pb if w else 0.0, 1.0 if w else 0.0


@pair_term(inline=True)
def inside_fluid(a, b, k, args):
    return inside(a, b, args[4][b], args)


@pair_term(inline=True)
def inside_wall(a, b, k, args):
    pr, wall_own = args[4], args[5]
    return inside(a, b, pr[b] if wall_own else pr[a], args)
