"""The compiled pair loops every scheme is made of: a template, never imported itself.

Each pass gathers, for each particle a, a sum over the rows of a neighbour table, so the loops
are parallel without racing writes and give the same bits on every run with one thread.
The kernel enters as its compiled shape functions and per-particle tensors G (see
:mod:`sphlab.kernels.tensor`); the pair kernel is symmetrised as the kernel's ``pair``
parameter selects (:mod:`sphlab.kernels.symmetrization`: by default the mean of the two
particles' kernels), which makes every gradient term antisymmetric in (a, b) and so conserves
linear momentum. For an isotropic kernel the two are equal and one evaluation is made.

The plugins' compiled functions (``shape``, ``dshape``, ``sym_w``, ``sym_grad``, ``project``)
are globals of this module, bound in the block below, so that numba inlines them and caches the
result on disk. :func:`sphlab.specialize.engine_passes` writes, per combination of plugins, a
copy of this file with that block binding them, and imports the copy; this file is never
imported as ``sphlab.schemes.passes`` (it refuses), so no loop can run with a binding nobody
chose. The viscosity operator's ``pair`` is bound into the viscous loops of
sphlab/schemes/viscous_passes.py alone, which ``engine_passes`` serves beside these. A plugin's
numbers reach its functions as a (named) tuple of floats (``wprm`` for the wall model's ``project``,
``vprm`` for the viscosity operator's ``pair``: :meth:`sphlab.registry.Plugin.compiled_params`),
so one compiled loop serves every value.

The read-only inputs travel in small named tuples (:mod:`sphlab.loop_inputs`, built by
:class:`sphlab.state.State`), so that a scheme's step reads as the paper's sequence of
operations:

    kern  = Kern(sdet, g00, g01, g10, g11)        the kernel geometry: sigma det G, G (a OneKern:
                                                  one kernel for every pair, evaluated once)
    rows  = Rows(table, counts, first)            the neighbour table (fluid neighbours first)
    props = Props(m, nx, ny, kind, noslip, curv)  per-particle constants: mass, wall normal,
                                                  flags, wall curvature (sphlab.walls.surface)

Outputs (and anything a loop writes) are always separate arguments: numba may lose writes
through arrays unpacked from a tuple inside a ``parallel=True`` loop (numba issue 5872).

Wall particles of the scene take part in all sums. Which density a wall particle b has in a
fluid-wall pair term is the wall model's ``wall_density`` (``wall_own``): its own summation
density (the paper's Eq. 4 read literally), or the fluid particle's (a mirror, rho_b := rho_a).
The fluid particles are p[:nf]; the neighbour table lists each row's fluid neighbours first
(``first`` of them, ``NeighborList(n_first=nf)``), so a pass sums its fluid and its wall
neighbours through two pair terms (the engine's ``gather``) and never tests a neighbour's kind.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from sphlab.space import displacement

if __name__ == "sphlab.schemes.passes":
    raise ImportError("sphlab/schemes/passes.py is the template of the engine's loops, with no "
                      "plugins bound; get the loops from sphlab.specialize.engine_passes()")


# --- plugin bindings: sphlab.specialize writes a copy of this module with these lines replaced
# --- end of plugin bindings
# (then sphlab/schemes/prelude.py: FAST, pair_w, pair_geometry, wall_term, and the engine's
# gather, gather_fluid, gather_row, pair_term)


@nb.njit(cache=True, fastmath=FAST)
def density_pass(w0, kern, rows, x, y, period, m, n, rho):
    """Eq. 1, rho_a = m_a W_aa + sum_b m_b W_ab, for particles a < n (self term included)."""
    density_range(w0, kern, rows, x, y, period, m, 0, n, rho)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def density_range(w0, kern, rows, x, y, period, m, lo, hi, rho):
    """Eq. 1 for the particles lo <= a < hi (the walls alone: lo = nf, hi = n); w0 = w(0)."""
    sdet = kern.sdet
    for a in nb.prange(lo, hi):
        rho[a] = gather_row(density_term, (m[a] * sdet[a] * w0,), a, rows,
                            (kern, x, y, period, m))[0]


@pair_term
def density_term(a, b, k, args):
    """m_b W_ab, over fluid and wall neighbours alike."""
    kern, x, y, period, m = args
    rx, ry = displacement(x[a], y[a], x[b], y[b], period)
    return (m[b] * pair_w(kern, a, b, rx, ry),)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def density_gradient_pass(w0, kern, rows, x, y, period, m, n, rho, pgx, pgy):
    """Eq. 1 for particles a < n, as :func:`density_pass`, and grad_a W_ab of each pair of
    the rows into pgx[a, k], pgy[a, k], for :func:`stored_pressure_pass` at the same
    positions. With two kernels a pair (particles of different orientations) the pair
    geometry is most of the corrector's work: computed once, it serves both passes."""
    # Two loops with the kernel's one-or-two as a literal: with pair_w and pair_geometry (or
    # single_kernel) in a loop that stores per pair, LLVM kept the loop scalar (3.1x slower).
    sdet, g00, g01, g10, g11 = kern.sdet, kern.g00, kern.g01, kern.g10, kern.g11
    table, counts = rows.table, rows.counts
    if single_kernel(kern):
        for a in nb.prange(n):
            rho[a] = _gradient_row(True, a, w0, sdet, g00, g01, g10, g11, table, counts, x, y,
                                   period, m, pgx, pgy)
    else:
        for a in nb.prange(n):
            rho[a] = _gradient_row(False, a, w0, sdet, g00, g01, g10, g11, table, counts, x, y,
                                   period, m, pgx, pgy)


@nb.njit(cache=True, inline="always", fastmath=FAST)
def _gradient_row(one, a, w0, sdet, g00, g01, g10, g11, table, counts, x, y, period, m, pgx,
                  pgy):
    """Row a of :func:`density_gradient_pass`: stores the pair gradients, returns rho_a."""
    s = m[a] * sdet[a] * w0
    for k in range(counts[a]):
        b = table[a, k]
        rx, ry = displacement(x[a], y[a], x[b], y[b], period)
        gx, gy = sym_grad(dshape, one, rx, ry, sdet[a], sdet[b], g00[a], g01[a], g10[a], g11[a],
                          g00[b], g01[b], g10[b], g11[b])
        s += m[b] * sym_w(shape, one, rx, ry, sdet[a], sdet[b], g00[a], g01[a], g10[a], g11[a],
                          g00[b], g01[b], g10[b], g11[b])
        pgx[a, k] = gx
        pgy[a, k] = gy
    return s


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def stored_pressure_pass(rows, x, y, period, props, pt, nf, c, wall_own, wprm, pgx, pgy, outx,
                         outy):
    """:func:`pressure_pass` from the gradients :func:`density_gradient_pass` stored (the
    positions for the wall normals only)."""
    for a in nb.prange(nf):
        sx, sy = gather(stored_pressure_fluid, stored_pressure_wall, (0.0, 0.0), a, rows,
                        (x, y, period, props, pt, wall_own, wprm, pgx, pgy))
        outx[a] = -c * sx
        outy[a] = -c * sy


@pair_term
def stored_pressure_fluid(a, b, k, args):
    _, _, _, props, pt, _, _, pgx, pgy = args
    f = props.m[b] * (pt[a] + pt[b])
    return f * pgx[a, k], f * pgy[a, k]


@pair_term
def stored_pressure_wall(a, b, k, args):
    x, y, period, props, pt, wall_own, wprm, pgx, pgy = args
    f = props.m[b] * (pt[a] + (pt[b] if wall_own else pt[a]))
    rx, ry = displacement(x[a], y[a], x[b], y[b], period)
    return wall_term(props, b, rx, ry, f * pgx[a, k], f * pgy[a, k], wprm)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def corrector_torque(rows, x, y, period, m, pt, nf, c, pg, tau):
    """tau_a += 1/2 sum_b (r_ab x f_ab)_z over fluid pairs: particle a's share of the torque of
    one correction, with f_ab = -C m_a m_b (pt_a + pt_b) grad_a W_ab (the stored gradients
    ``pg``, at the tentative positions) and the lever r_ab at the step's positions (x, y),
    about which a step's change of angular momentum is taken (x(t + dt) = x(t) + dt v).
    Each pair's torque is shared equally by its two particles, so sum_a tau_a is the torque."""
    for a in nb.prange(nf):
        s = gather_fluid(torque_term, (0.0,), a, rows, (x, y, period, m, pt, pg))[0]
        tau[a] += -0.5 * c * m[a] * s


@pair_term
def torque_term(a, b, k, args):
    x, y, period, m, pt, pg = args
    rx, ry = displacement(x[a], y[a], x[b], y[b], period)
    return (m[b] * (pt[a] + pt[b]) * (rx * pg[1][a, k] - ry * pg[0][a, k]),)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def couple_weights(kern, rows, x, y, xs, ys, period, nf, lever):
    """lever_a = sum_b W_ab (r_ab . r*_ab) over fluid neighbours: the torque about the step's
    positions (r) of unit couple forces W_ab z x r*_ab at the tentative ones (r*)."""
    for a in nb.prange(nf):
        lever[a] = gather_fluid(lever_term, (0.0,), a, rows, (kern, x, y, xs, ys, period))[0]


@pair_term
def lever_term(a, b, k, args):
    kern, x, y, xs, ys, period = args
    rx, ry = displacement(x[a], y[a], x[b], y[b], period)
    sx, sy = displacement(xs[a], ys[a], xs[b], ys[b], period)
    return (pair_w(kern, a, b, sx, sy) * (rx * sx + ry * sy),)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def couple_pass(kern, rows, xs, ys, period, m, nf, tau, lever, vx, vy):
    """The counter-torque of a torque-free corrector (docs/method.md, "A torque-free
    corrector"): tangential pair forces f_ab = lambda_ab z x r*_ab with

        lambda_ab = -(tau_a / lever_a + tau_b / lever_b) W_ab,

    symmetric in (a, b), so sum f = 0 (linear momentum kept) and their torque is
    -sum_a tau_a, the corrector's own, spread over each particle's kernel neighbourhood.
    A particle without fluid neighbours (lever 0) gives nothing; its torque stays."""
    for a in nb.prange(nf):
        ta = tau[a] / lever[a] if lever[a] > 0.0 else 0.0
        sx, sy = gather_fluid(couple_term, (0.0, 0.0), a, rows,
                              (kern, xs, ys, period, tau, lever, ta))
        vx[a] += sx / m[a]
        vy[a] += sy / m[a]


@pair_term
def couple_term(a, b, k, args):
    kern, xs, ys, period, tau, lever, ta = args
    rx, ry = displacement(xs[a], ys[a], xs[b], ys[b], period)
    tb = tau[b] / lever[b] if lever[b] > 0.0 else 0.0
    lam = -(ta + tb) * pair_w(kern, a, b, rx, ry)
    return -(lam * ry), lam * rx


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def pressure_pass(kern, rows, x, y, period, props, pt, nf, c, wall_own, wprm, outx, outy):
    """The symmetric pressure-gradient sum for fluid particles a < nf:

        out_a = -c sum_b m_b (pt_a + pt_b) grad_a W_ab,    pt = p / rho^2.

    With pt = (rho* - rho0) / rho*^2 and c = C it is the paper's velocity corrector (Eq. 4), a
    push from dense to sparse (grad_a W_ab points from a towards b); with pt = P / rho^2 and
    c = 1 it is the WCSPH pressure acceleration. Fluid-wall terms take the wall particle's own
    pt_b (``wall_own``; pt must then hold the walls' values too) or the mirror pt_b = pt_a, and
    pass through the wall model's ``project`` with the wall's normal at a (``wall_term``).
    """
    for a in nb.prange(nf):
        sx, sy = gather(pressure_fluid, pressure_wall, (0.0, 0.0), a, rows,
                        (kern, x, y, period, props, pt, wall_own, wprm))
        outx[a] = -c * sx
        outy[a] = -c * sy


@pair_term
def pressure_fluid(a, b, k, args):
    kern, x, y, period, props, pt, _, _ = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    f = props.m[b] * (pt[a] + pt[b])
    return f * gx, f * gy


@pair_term
def pressure_wall(a, b, k, args):
    kern, x, y, period, props, pt, wall_own, wprm = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    f = props.m[b] * (pt[a] + (pt[b] if wall_own else pt[a]))
    return wall_term(props, b, rx, ry, f * gx, f * gy, wprm)


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def continuity_pass(kern, rows, x, y, period, props, vx, vy, rho, nf, dhc, eta2, wprm, drho):
    """d rho_a/dt = sum_b m_b (v_a - v_b) . grad_a W_ab + delta-SPH, for fluid particles a < nf.

    ``dhc`` = delta h c (0: no diffusion; Molteni & Colagrossi 2009). Fluid-wall gradients go
    through the wall model's ``project``; the diffusion skips wall particles, whose mirrored
    density equals rho_a.
    """
    for a in nb.prange(nf):
        s, d = gather(continuity_fluid, continuity_wall, (0.0, 0.0), a, rows,
                      (kern, x, y, period, props, vx, vy, rho, eta2, wprm))
        drho[a] = s + (dhc * d if dhc > 0.0 else 0.0)  # d is summed unconditionally


@pair_term
def continuity_fluid(a, b, k, args):
    """The divergence term and the delta-SPH diffusion term, summed at dhc = 0 too, where the
    pass drops it: a branch on dhc here kept the loop from vectorising."""
    kern, x, y, period, props, vx, vy, rho, eta2, _ = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    m = props.m
    return (m[b] * ((vx[a] - vx[b]) * gx + (vy[a] - vy[b]) * gy),
            m[b] / rho[b] * 2.0 * (rho[a] - rho[b]) * (rx * gx + ry * gy)
            / (rx * rx + ry * ry + eta2))


@pair_term
def continuity_wall(a, b, k, args):
    kern, x, y, period, props, vx, vy, _, _, wprm = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    px, py = wall_term(props, b, rx, ry, gx, gy, wprm)
    return props.m[b] * ((vx[a] - vx[b]) * px + (vy[a] - vy[b]) * py), 0.0


@nb.njit(cache=True)
def homogenisation_pressure(rho, rho0, pt, n):
    """pt = (rho - rho0) / rho^2, the corrector's pressure term of Eq. 4, for particles a < n."""
    for a in range(n):
        pt[a] = (rho[a] - rho0) / (rho[a] * rho[a])


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def ghost_velocity_pass(kern, rows, x, y, period, vx, vy, nf, n, gvx, gvy):
    """Ghost velocities of the wall particles nf <= w < n (Adami, Hu & Adams, JCP 231, 2012,
    Eq. 22-23): the fluid's velocity extrapolated through the wall,

        v_ghost_w = 2 v_w - v~_w,    v~_w = sum_f v_f W_wf / sum_f W_wf   (fluid f only),

    with v_w the wall's own velocity. The wall particle then carries the reflection of the
    fluid velocity about the wall's, so the interpolated velocity takes the wall's value on
    the wall surface (halfway between the particles it reflects), not at the wall rows.
    A wall particle without fluid in its support carries the wall's velocity.
    """
    for w in nb.prange(nf, n):
        sw, su, sv = gather_fluid(ghost_term, (0.0, 0.0, 0.0), w, rows,
                                  (kern, x, y, period, vx, vy))
        some = sw > 0.0
        gvx[w] = 2.0 * vx[w] - (su / sw if some else vx[w])
        gvy[w] = 2.0 * vy[w] - (sv / sw if some else vy[w])


@pair_term
def ghost_term(w, b, k, args):
    """(W_wb, W_wb v_b) for a fluid particle b of wall particle w's row."""
    kern, x, y, period, vx, vy = args
    rx, ry = displacement(x[w], y[w], x[b], y[b], period)
    ww = pair_w(kern, w, b, rx, ry)
    return ww, ww * vx[b], ww * vy[b]


@nb.njit(cache=True)
def tentative_move(x, y, vx, vy, dt, xs, ys, ref_x, ref_y, period, nf, shift2):
    """x* = x + v dt for the fluid, and the largest squared shift from the neighbour table's
    positions (``shift2`` on entry: the walls', whose tentative positions are fixed)."""
    for a in range(nf):
        xs[a] = x[a] + dt * vx[a]
        ys[a] = y[a] + dt * vy[a]
        dx, dy = displacement(xs[a], ys[a], ref_x[a], ref_y[a], period)
        shift2 = max(shift2, dx * dx + dy * dy)
    return shift2


@nb.njit(cache=True)
def corrector_iterations(w0, kern, rows, ref, x, y, period, props, ctl, wprm, vx, vy, xs, ys,
                         rho, pt, dvx, dvy, pg, tau):
    """Up to ``n_iter`` corrector iterations of the density homogenisation, in compiled code:

        x* = x + v dt (fluid; walls are already at xs), rho* (Eq. 1), pt = (rho* - rho0)/rho*^2,
        dv = -C sum_b m_b (pt_a + pt_b) grad_a W_ab (Eq. 4), v += dv (Eq. 5).

    ``ctl`` = (n_iter, dt, C, rho0, nf, wall_own, torque); ``ref`` = (ref_x, ref_y, rebuild_shift): the
    neighbour table's positions and its rebuild rule (NeighborList.rebuild_shift). rho* and pt
    are summed for the walls too when their own density enters the wall terms (``wall_own``);
    with the mirror they would never be read.

    With two kernels a pair (``kern`` a Kern, not a OneKern: orientations differ) the density
    pass stores each pair's gradient in ``pg`` = (pgx, pgy), arrays of at least the rows' longest
    count as columns, and the correction reads them; else ``pg`` is not touched. With
    ``torque`` (a torque-free corrector) the gradients are always stored, and each
    correction's torque shares are added to ``tau`` (:func:`corrector_torque`).

    Returns the number of iterations done: fewer than ``n_iter`` when a tentative position has
    moved more than the rebuild shift from where the neighbour table was built (the caller
    rebuilds the table at xs and calls again for the rest).
    """
    n_iter, dt, c, rho0, nf, wall_own, torque = ctl
    ref_x, ref_y, rebuild_shift = ref
    walls2 = 0.0  # the walls' tentative positions do not change within a step: their shift, once
    for a in range(nf, x.size):
        dx, dy = displacement(xs[a], ys[a], ref_x[a], ref_y[a], period)
        walls2 = max(walls2, dx * dx + dy * dy)
    nd = x.size if wall_own else nf
    for it in range(n_iter):
        shift2 = tentative_move(x, y, vx, vy, dt, xs, ys, ref_x, ref_y, period, nf, walls2)
        if np.sqrt(shift2) > rebuild_shift:
            return it
        if single_kernel(kern) and not torque:
            density_pass(w0, kern, rows, xs, ys, period, props.m, nd, rho)
            homogenisation_pressure(rho, rho0, pt, nd)
            pressure_pass(kern, rows, xs, ys, period, props, pt, nf, c, wall_own, wprm, dvx, dvy)
        else:
            density_gradient_pass(w0, kern, rows, xs, ys, period, props.m, nd, rho, pg[0], pg[1])
            homogenisation_pressure(rho, rho0, pt, nd)
            stored_pressure_pass(rows, xs, ys, period, props, pt, nf, c, wall_own, wprm, pg[0],
                                 pg[1], dvx, dvy)
            if torque:
                corrector_torque(rows, x, y, period, props.m, pt, nf, c, pg, tau)
        for a in range(nf):
            vx[a] += dvx[a]
            vy[a] += dvy[a]
    return n_iter
