"""The compiled loops of projection ISPH (sphlab.schemes.projection_isph): a template, never
imported itself, bound by :func:`sphlab.specialize.passes_for` like the engine's passes.

Every loop gathers per row of the neighbour table (a row writes only its own outputs), so the
``prange`` loops never race and give the same bits with any thread count (docs/determinism.md).
The pair geometry (minimum image, the symmetrised kernel gradient of the run's kernel) and the
fluid-wall term (the wall model's ``project`` with the wall's normal at the fluid particle)
are the engine's: ``pair_geometry`` and ``wall_term`` of sphlab/schemes/prelude.py, spliced in
after the bindings.
"""

from __future__ import annotations

import numba as nb
import numpy as np

if __name__ == "sphlab.schemes.isph_loops":
    raise ImportError("sphlab/schemes/isph_loops.py is a template of loops with no plugins "
                      "bound; get the loops from sphlab.specialize.passes_for()")


# --- plugin bindings: sphlab.specialize writes a copy of this module with these lines replaced
# --- end of plugin bindings
# (then sphlab/schemes/prelude.py: FAST, pair_w, pair_geometry, wall_term, and the engine's
# gather, gather_fluid, gather_row, pair_term)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def ppe_matrix(kern, rows, x, y, period, m, rho, n, eta2, indptr, indices, data):
    """The PPE matrix K = -m_a (SPH Laplacian) in CSR form over the particles a < n, each row's
    diagonal first (row a spans indptr[a] .. indptr[a + 1] = indptr[a] + 1 + counts[a]):

        K_ab = m_a m_b 8 / (rho_a + rho_b)^2  r_ab . grad_a W_ab / (|r_ab|^2 + eta2)   (b != a)
        K_aa = -sum_b K_ab,

    so that (K p)_a = -m_a [div (grad p / rho)]_a in Cummins & Rudman's (1999, Eq. 23)
    discretisation. K_ab = K_ba (r . grad W is even in (a, b)): symmetric, and positive
    semi-definite with the constant vector as its null space (row sums are 0).
    """
    table, counts = rows.table, rows.counts
    for a in nb.prange(n):
        start = indptr[a]
        diag = 0.0
        for k in range(counts[a]):
            b = table[a, k]
            rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
            rs = rho[a] + rho[b]
            c = m[a] * m[b] * 8.0 / (rs * rs) * (rx * gx + ry * gy) / (rx * rx + ry * ry + eta2)
            indices[start + 1 + k] = b
            data[start + 1 + k] = c
            diag -= c
        indices[start] = a
        data[start] = diag


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def divergence(kern, rows, x, y, period, props, vx, vy, rho, nf, n, wprm, div):
    """div v_a = (1 / rho_a) sum_b m_b (v_b - v_a) . grad_a W_ab for every particle a < n.

    A fluid row's wall terms, and a wall row's fluid terms, take the gradient through the wall
    model's ``project`` with the wall's normal at the fluid particle (as the engine's continuity
    pass), so that a flow sliding along normal-only walls is not compressed by their corrugation;
    wall-wall terms are plain (walls move rigidly: zero, or the plate's shear with the lid).
    """
    for a in nb.prange(n):
        s = gather(divergence_fluid, divergence_wall, (0.0,), a, rows,
                   (kern, x, y, period, props, vx, vy, nf, wprm))[0]
        div[a] = s / rho[a]


@pair_term
def divergence_fluid(a, b, k, args):
    """A fluid neighbour: projected with a's normal if a is a wall particle (the normal at
    b's foot on a's wall)."""
    kern, x, y, period, props, vx, vy, nf, wprm = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    px, py = wall_term(props, a, -rx, -ry, gx, gy, wprm)
    wall_a = a >= nf
    gx = px if wall_a else gx
    gy = py if wall_a else gy
    return (props.m[b] * ((vx[b] - vx[a]) * gx + (vy[b] - vy[a]) * gy),)


@pair_term
def divergence_wall(a, b, k, args):
    """A wall neighbour: projected with b's normal if a is fluid."""
    kern, x, y, period, props, vx, vy, nf, wprm = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    px, py = wall_term(props, b, rx, ry, gx, gy, wprm)
    wall_a = a >= nf
    gx = gx if wall_a else px
    gy = gy if wall_a else py
    return (props.m[b] * ((vx[b] - vx[a]) * gx + (vy[b] - vy[a]) * gy),)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def shifting_terms(kern, rows, x, y, period, props, vx, vy, rho, rho0, nf, wprm, cgrad, vgrad):
    """Per fluid particle a < nf, for the particle shifting of Lind et al. (JCP 231, 2012):

        grad C_a = sum_b V_b grad_a W_ab    (the concentration gradient; V_b = m_b / rho_b,
                                             m_b / rho0 for a wall particle)
        grad v_a = sum_b (m_b / rho_b) (v_b - v_a) (x) grad_a W_ab   (for the Taylor correction)

    into cgrad (nf, 2) and vgrad (nf, 4) = (du/dx, du/dy, dv/dx, dv/dy). Wall neighbours
    count, their gradient through the wall model's ``project`` (vx, vy: the velocities the
    viscous terms see, ghosts for no-slip walls, so that the gradient continues the profile);
    slip walls' particles count in grad C only.
    """
    for a in nb.prange(nf):
        args = (kern, x, y, period, props, vx, vy, rho, rho0, wprm)
        cx, cy, g0, g1, g2, g3 = gather(shifting_fluid, shifting_wall,
                                        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), a, rows, args)
        cgrad[a, 0] = cx
        cgrad[a, 1] = cy
        vgrad[a, 0] = g0
        vgrad[a, 1] = g1
        vgrad[a, 2] = g2
        vgrad[a, 3] = g3


@nb.njit(cache=True, inline="always", fastmath=FAST)
def shifting_pair(a, b, gx, gy, vc, keep, args):
    """(V_b grad W, V_b (v_b - v_a) (x) grad W), with V_b = vc for grad C and the velocity
    difference scaled by ``keep``."""
    _, _, _, _, props, vx, vy, rho, _, _ = args
    v = props.m[b] / rho[b]
    du = keep * (vx[b] - vx[a])
    dv = keep * (vy[b] - vy[a])
    return vc * gx, vc * gy, v * du * gx, v * du * gy, v * dv * gx, v * dv * gy


@pair_term
def shifting_fluid(a, b, k, args):
    kern, x, y, period, props, _, _, rho, _, _ = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    return shifting_pair(a, b, gx, gy, props.m[b] / rho[b], 1.0, args)


@pair_term
def shifting_wall(a, b, k, args):
    """A wall particle's volume is its lattice's, m / rho0: its own summation density is low
    in the outer rows (nothing beyond), which would push the fluid off the wall; a slip wall's
    particles carry no velocity the fluid's gradient continues into."""
    kern, x, y, period, props, _, _, _, rho0, wprm = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    px, py = wall_term(props, b, rx, ry, gx, gy, wprm)
    keep = 0.0 if props.noslip[b] == 0 else 1.0
    return shifting_pair(a, b, px, py, props.m[b] / rho0, keep, args)


@nb.njit(cache=True)
def row_pointers(counts, n, indptr):
    """indptr[a + 1] = indptr[a] + 1 + counts[a]: each row its diagonal and its neighbours."""
    indptr[0] = 0
    for a in range(n):
        indptr[a + 1] = indptr[a] + 1 + counts[a]
    return indptr[n]


@nb.njit(cache=True)
def apply_shift(x, y, vx, vy, cgrad, vgrad, coeff, h, dt, nf):
    """dr_a = -D_a grad C_a, D_a = coeff h |v_a| dt (Skillen et al. 2013's form of Lind et
    al.'s D), and v_a += (dr_a . grad) v_a (Lind et al. 2012, Eq. 13: the velocity carried to
    the shifted position). Returns the largest shift."""
    big = 0.0
    for a in range(nf):
        d = coeff * h * np.sqrt(vx[a] * vx[a] + vy[a] * vy[a]) * dt
        sx = -d * cgrad[a, 0]
        sy = -d * cgrad[a, 1]
        vx[a] += sx * vgrad[a, 0] + sy * vgrad[a, 1]
        vy[a] += sx * vgrad[a, 2] + sy * vgrad[a, 3]
        x[a] += sx
        y[a] += sy
        big = max(big, np.sqrt(sx * sx + sy * sy))
    return big


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def difference_gradient(kern, rows, x, y, period, props, pr, rho, nf, wprm, outx, outy):
    """-(1 / rho_a) grad p_a = -(1 / rho_a) sum_b (m_b / rho_b) (p_b - p_a) grad_a W_ab for the
    fluid a < nf: the difference form, blind to the pressure's free constant (so no uniform
    pressure acts on a disordered lattice). Wall neighbours take their own solved pressure,
    their gradient through the wall model's ``project``.
    """
    for a in nb.prange(nf):
        sx, sy = gather(difference_fluid, difference_wall, (0.0, 0.0), a, rows,
                        (kern, x, y, period, props, pr, rho, wprm))
        outx[a] = -sx / rho[a]
        outy[a] = -sy / rho[a]


@pair_term
def difference_fluid(a, b, k, args):
    kern, x, y, period, props, pr, rho, _ = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    f = props.m[b] / rho[b] * (pr[b] - pr[a])
    return f * gx, f * gy


@pair_term
def difference_wall(a, b, k, args):
    kern, x, y, period, props, pr, rho, wprm = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    f = props.m[b] / rho[b] * (pr[b] - pr[a])
    return wall_term(props, b, rx, ry, f * gx, f * gy, wprm)
