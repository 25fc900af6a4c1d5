"""The particle-shifting loop of delta-plus SPH: a template, never imported itself.

:func:`sphlab.specialize.passes_for` reads this file as text and writes a copy with the run's
kernel and wall-model functions (those its code and the prelude read) bound in the block
below and sphlab's prelude after it (``FAST``, ``pair_w``, ``pair_geometry`` and the engine's
``gather``), so that they are inlined into the loop and numba caches it on disk. Each row
writes only its own outputs (a gather), so a ``prange`` loop gives the same bits with any
thread count.
"""

import numba as nb

if __name__ == "sphlab_deltaplus.shift_loops":
    raise ImportError("sphlab_deltaplus/shift_loops.py is a template with no plugins bound; "
                      "get its loop from sphlab.specialize.passes_for")


# --- plugin bindings: sphlab.specialize writes a copy of this module with these lines replaced
# --- end of plugin bindings


@nb.njit(cache=True, parallel=True, fastmath=FAST)
def shift_pass(kern, rows, x, y, period, props, rho, nf, wall_own, coef, r_tic, n_tic, w_dx,
               dx_out, dy_out):
    """The shift of each fluid particle a < nf (Sun, Colagrossi, Marrone & Zhang 2017,
    CMAME 315, 25), their particle shifting technique:

        dr_a = -coef sum_b [1 + r_tic (W_ab / W(dx))^n_tic] V_b grad_a W_ab,   V_b = m_b / rho_b,

    over fluid and wall neighbours: the wall particles enter whole, as the paper's ghost
    particles do (not through the wall model's ``project``: the measured reason is in the
    package's README). A wall particle's density is its own (``wall_own``) or, as the wall
    model mirrors it, the fluid particle's. The bracket's second term (their anti-clustering
    term) pushes apart pairs closer than dx.
    """
    for a in nb.prange(nf):
        sx, sy = gather(shift_fluid, shift_wall, (0.0, 0.0), a, rows,
                        (kern, x, y, period, props, rho, wall_own, r_tic, n_tic, w_dx))
        dx_out[a] = -coef * sx
        dy_out[a] = -coef * sy


@nb.njit(cache=True, inline="always", fastmath=FAST)
def shift_pair(a, b, rho_b, args):
    """[1 + r_tic (W_ab / W(dx))^n_tic] V_b grad_a W_ab."""
    kern, x, y, period, props, _, _, r_tic, n_tic, w_dx = args
    rx, ry, gx, gy = pair_geometry(kern, a, b, x, y, period)
    f = (1.0 + r_tic * (pair_w(kern, a, b, rx, ry) / w_dx) ** n_tic) * props.m[b] / rho_b
    return f * gx, f * gy


@pair_term
def shift_fluid(a, b, k, args):
    return shift_pair(a, b, args[5][b], args)


@pair_term
def shift_wall(a, b, k, args):
    rho, wall_own = args[5], args[6]
    return shift_pair(a, b, rho[b] if wall_own else rho[a], args)
