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
# (then sphlab/schemes/prelude.py: FAST, pair_w, pair_geometry, wall_term)


@nb.njit(cache=True, inline="always", fastmath=FAST)
def stress_dot(vxa, vya, dua, dva, rho_a, vxb, vyb, dub, dvb, rho_b, gx, gy):
    """(1/2) (A_a + A_b) . grad W with A = rho v (v~ - v)^T: (A . g)_i = rho v_i (v~ - v) . g."""
    sa = rho_a * (dua * gx + dva * gy)
    sb = rho_b * (dub * gx + dvb * gy)
    return 0.5 * (vxa * sa + vxb * sb), 0.5 * (vya * sa + vyb * sb)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def momentum_pass(kern, rows, x, y, period, props, rho, pr, pavg, vel, nf, wall_own, wprm,
                  conservative, ax, ay):
    """The transport-velocity momentum equation without viscosity, for fluid particles a < nf
    (Adami, Hu & Adams 2013, Eq. 8; Ramachandran & Puri 2019, for internal flows):

        a_a = 1/m_a sum_b (V_a^2 + V_b^2) [-(p~_ab - pavg_a) grad W + (A_a + A_b)/2 . grad W],
        p~_ab = (rho_b p_a + rho_a p_b) / (rho_a + rho_b),   A = rho v (v~ - v)^T.

    ``vel`` = (vx, vy, tvx, tvy). ``pavg`` is 0, or each particle's neighbourhood mean pressure
    (EDAC's subtraction, after Basa, Quinlan & Lastiwka 2009). Wall particles carry no
    transport correction (v~ = v): they add the pressure term only.

    ``conservative``: the stress term above (pair terms, momentum conserved), or else its
    Galilean-invariant part a_a += sum_b V_b (v_b - v_a) ((v~_a - v_a) . grad W), zero for a
    uniform v on any arrangement (sphlab/schemes/transport.py, "stress").
    """
    table, counts, first = rows
    m = props.m
    vx, vy, tvx, tvy = vel
    for a in nb.prange(nf):
        ra = rho[a]
        va = m[a] / ra
        dua, dva = tvx[a] - vx[a], tvy[a] - vy[a]
        sx = 0.0
        sy = 0.0
        qx = 0.0
        qy = 0.0
        for k in range(first[a]):
            b = table[a, k]
            rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
            rb = rho[b]
            vb = m[b] / rb
            w = va * va + vb * vb
            pab = (rb * pr[a] + ra * pr[b]) / (ra + rb) - pavg[a]
            if conservative:
                tx, ty = stress_dot(vx[a], vy[a], dua, dva, ra, vx[b], vy[b], tvx[b] - vx[b],
                                    tvy[b] - vy[b], rb, gx, gy)
                sx += w * (tx - pab * gx)
                sy += w * (ty - pab * gy)
            else:
                dg = vb * (dua * gx + dva * gy)
                sx -= w * pab * gx
                sy -= w * pab * gy
                qx += dg * (vx[b] - vx[a])
                qy += dg * (vy[b] - vy[a])
        for k in range(first[a], counts[a]):
            b = table[a, k]
            rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
            rb = rho[b] if wall_own else ra
            vb = m[b] / rb
            w = va * va + vb * vb
            pab = (rb * pr[a] + ra * (pr[b] if wall_own else pr[a])) / (ra + rb) - pavg[a]
            c = -w * pab
            fx, fy = wall_term(props, b, rx, ry, c * gx, c * gy, wprm)
            sx += fx
            sy += fy
        ax[a] = sx / m[a] + qx
        ay[a] = sy / m[a] + qy


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def background_pass(kern, rows, x, y, period, props, rho, nf, pb, wall_own, wprm, bx, by):
    """The background-pressure acceleration of the transport velocity, fluid a < nf (Adami, Hu
    & Adams 2013, Eq. 13): b_a = -(p_b / m_a) sum_b (V_a^2 + V_b^2) grad W, over fluid and wall
    neighbours; zero on a uniform lattice, it pushes particles from crowded to sparse places."""
    table, counts, first = rows
    m = props.m
    for a in nb.prange(nf):
        va = m[a] / rho[a]
        sx = 0.0
        sy = 0.0
        for k in range(first[a]):
            b = table[a, k]
            rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
            vb = m[b] / rho[b]
            w = va * va + vb * vb
            sx += w * gx
            sy += w * gy
        for k in range(first[a], counts[a]):
            b = table[a, k]
            rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
            vb = m[b] / (rho[b] if wall_own else rho[a])
            w = va * va + vb * vb
            fx, fy = wall_term(props, b, rx, ry, w * gx, w * gy, wprm)
            sx += fx
            sy += fy
        bx[a] = -pb * sx / m[a]
        by[a] = -pb * sy / m[a]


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
    table, counts, first = rows
    m = props.m
    c2, nu_e, eps = coef
    for a in nb.prange(nf):
        ra = rho[a]
        va = m[a] / ra
        s = 0.0
        d = 0.0
        for k in range(first[a]):
            b = table[a, k]
            rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
            rb = rho[b]
            vb = m[b] / rb
            s += vb * ((vx[a] - vx[b]) * gx + (vy[a] - vy[b]) * gy)
            eta = 2.0 * ra * rb / (ra + rb)
            d += ((va * va + vb * vb) * eta * (pr[a] - pr[b]) * (rx * gx + ry * gy)
                  / (rx * rx + ry * ry + eps))
        for k in range(first[a], counts[a]):
            b = table[a, k]
            rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
            px, py = wall_term(props, b, rx, ry, gx, gy, wprm)
            rb = rho[b] if wall_own else ra
            vb = m[b] / rb
            s += vb * ((vx[a] - vx[b]) * px + (vy[a] - vy[b]) * py)
            eta = 2.0 * ra * rb / (ra + rb)
            pw = pr[b] if wall_own else pr[a]
            d += ((va * va + vb * vb) * eta * (pr[a] - pw) * (rx * px + ry * py)
                  / (rx * rx + ry * ry + eps))
        dp[a] = ra * c2 * s + nu_e * d / m[a]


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
    table, first = rows.table, rows.first
    vx, vy, gx, gy = vel
    nx, ny, curv = nrm
    for w in nb.prange(nf, n):
        sw = 0.0
        sp = 0.0
        for k in range(first[w]):
            b = table[w, k]
            rx, ry = displacement(x[w], y[w], x[b], y[b], period)
            ww = pair_w(kern, w, b, rx, ry)
            # the normal n_f at b's foot point and the curvature kappa_f of the wall's parallel
            # curve through b (1 / R_f on a circle): as wall_normal, whose |n_w - kappa d| is
            # R_f / R_w there
            ux = nx[w] + curv[w] * rx
            uy = ny[w] + curv[w] * ry
            sn = 1.0 / np.sqrt(ux * ux + uy * uy)
            fx, fy = ux * sn, uy * sn
            vn = vx[b] * fx + vy[b] * fy
            kv = curv[w] * sn * (vx[b] * vx[b] + vy[b] * vy[b] - vn * vn)  # a_f = kv n_f
            sw += ww
            sp += ww * (pr[b] + rho[b] * ((gx[b] - kv * fx) * rx + (gy[b] - kv * fy) * ry))
        out[w] = sp / sw if sw > 0.0 else 0.0


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def average_pressure_pass(kern, rows, x, y, period, pr, nf, wall_own, out):
    """Each fluid particle's mean pressure over itself and the neighbours inside its kernel's
    support (W_ab > 0; the table also lists the skin's), walls as their own or the mirror p_a."""
    table, counts, first = rows
    for a in nb.prange(nf):
        s = pr[a]
        c = 1.0
        for k in range(counts[a]):
            b = table[a, k]
            rx, ry = displacement(x[a], y[a], x[b], y[b], period)
            inside = pair_w(kern, a, b, rx, ry) > 0.0
            pb = pr[b] if (b < nf) or wall_own else pr[a]
            s += pb if inside else 0.0
            c += 1.0 if inside else 0.0
        out[a] = s / c
