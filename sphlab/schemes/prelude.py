"""The pair geometry every template of loops shares: spliced by :func:`sphlab.specialize.passes_for`
into each specialised copy, right after its plugin bindings, and never imported itself.

A template (sphlab's ``passes.py``, ``transport_loops.py``, ``isph_loops.py``, or another
package's) then finds, beside the bound plugin functions, ``pair_w`` (the symmetrised W_ab),
``pair_geometry`` (r_ab under the minimum image and the symmetrised grad_a W_ab, antisymmetric
in a, b) and ``wall_term`` (a fluid-wall pair term through the wall model's ``project``),
written once here, and the engine's ``FAST`` (the loops' fastmath flags), ``gather``,
``gather_fluid``, ``gather_row`` and ``pair_term`` (:mod:`sphlab.engine.gather`).
"""

if __name__ == "sphlab.schemes.prelude":
    raise ImportError("sphlab/schemes/prelude.py is spliced into the templates of loops by "
                      "sphlab.specialize.passes_for, never imported")

# --- prelude: sphlab.specialize copies the lines below into every specialised template
from sphlab.engine.gather import (FAST, gather, gather_fluid, gather_row,  # noqa: E402, F401
                                  pair_term)
from sphlab.loop_inputs import single_kernel  # noqa: E402
from sphlab.space import displacement  # noqa: E402
from sphlab.walls.surface import wall_normal  # noqa: E402

# Not inlined by numba (its inline="always" retypes a function at every call site): each loop
# then typed the kernel's whole chain again, which made compiling cost most of a cold start.
# Compiled once here with the loops' own flags, they are inlined by LLVM instead, and the loops
# still vectorise (the bench's guard counts the density loop's; docs/decisions.md has the rest).


@nb.njit(cache=True, fastmath=FAST)
def pair_w(kern, a, b, rx, ry):
    """W_ab, symmetrised as the kernel's ``pair`` parameter says (``sym_w``)."""
    one, sdet = single_kernel(kern), kern.sdet
    g00, g01, g10, g11 = kern.g00, kern.g01, kern.g10, kern.g11
    return sym_w(shape, one, rx, ry, sdet[a], sdet[b], g00[a], g01[a], g10[a], g11[a],
                 g00[b], g01[b], g10[b], g11[b])


@nb.njit(cache=True, fastmath=FAST)
def pair_geometry(kern, a, b, x, y, period):
    """r_ab = r_a - r_b under the minimum image, and grad_a W_ab (antisymmetric in a, b for
    either symmetrisation, ``sym_grad``): (rx, ry, gx, gy)."""
    one, sdet = single_kernel(kern), kern.sdet
    g00, g01, g10, g11 = kern.g00, kern.g01, kern.g10, kern.g11
    rx, ry = displacement(x[a], y[a], x[b], y[b], period)
    gx, gy = sym_grad(dshape, one, rx, ry, sdet[a], sdet[b], g00[a], g01[a], g10[a], g11[a],
                      g00[b], g01[b], g10[b], g11[b])
    return rx, ry, gx, gy


@nb.njit(cache=True, fastmath=FAST)
def wall_term(props, w, rx, ry, fx, fy, wprm):
    """A fluid-wall pair term (fx, fy) through the wall model's ``project``, with the normal of
    wall particle w's wall at the fluid particle, r = (rx, ry) from w
    (:func:`sphlab.walls.surface.wall_normal`: w's own normal on a flat wall)."""
    nx, ny = wall_normal(props.nx, props.ny, props.curv, w, rx, ry)
    return project(fx, fy, nx, ny, wprm)
