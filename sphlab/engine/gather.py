"""The pair loop, written once: a particle's sum of pair terms over its row of the neighbour
table, fluid neighbours first, then wall neighbours.

A pass of a scheme is a ``prange`` over particles that calls :func:`gather` (or
:func:`gather_fluid`, :func:`gather_row`) with its pair terms and writes its outputs; its file
then holds the terms, which read like the paper, and not the loop. A term is a compiled function

    term(a, b, k, args) -> tuple of floats       (b = table[a, k]; the same length every call)

summed element by element into the accumulator the pass starts from (``acc``: say (0.0, 0.0)
for a force, (m_a W_aa,) for a density). ``args`` is one tuple of whatever the terms read
(positions, the kernel geometry, a wall model's numbers); a term computes the pair geometry it
needs from it, so a pass whose terms share a loop computes it once per pair (the transport
schemes' momentum and background pressure). A term can read ``k`` for values stored per
pair (the corrector's stored gradients).

The terms reach the loop as arguments, and numba inlines the loop into the pass that calls it
(``inline="always"``), so that in the pass each term is a call of a global function, compiled
once and cached with the pass. Not inlined, the loop would receive each term as a run-time
value (numba's ``lower_constant_dispatcher``: the function object's address), and a pass
holding one cannot be cached (numba's "dynamic globals"; with a single term LLVM sometimes
optimised it away, which hid this). For the same reason the ``prange`` stays in the pass: a
``parallel=True`` loop that takes the terms as arguments is never cached. The loop body is a
few lines, so inlining it costs no noticeable typing; the terms themselves are compiled apart
and inlined by LLVM (:func:`pair_term`), as the prelude's pair functions are.
"""

from __future__ import annotations

import numba as nb
from numba.extending import overload

# The pair sums' fastmath flags, every template's (the prelude imports them): reassociation, so
# that the sums vectorise (not "fast" NaN/inf handling, which the stability monitor relies on).
# No "contract" (fused multiply-add): with numba 0.68 a parallel loop's FMA fusion differs
# between the freshly compiled code and the same code loaded from the disk cache, so a run's
# bits depended on whether the cache was warm (tests/test_determinism.py).
FAST = {"reassoc"}


def pair_term(fn=None, *, inline: bool = False):
    """A pair term's compilation: cached, the loops' fastmath flags, and numpy's error model (a
    division by zero gives inf or nan, as in the body of a ``prange`` loop, where numba uses it
    too; python's model would add a test and a raise to every division, which kept a loop
    holding one from vectorising). Compiled once and inlined by LLVM into the loops, like the
    prelude's pair functions; with ``inline`` numba inlines it instead (``@pair_term(inline=
    True)``), which a few loops measured faster with (docs/decisions.md)."""
    options = dict(cache=True, fastmath=FAST, error_model="numpy")
    if inline:
        options["inline"] = "always"
    if fn is None:
        return nb.njit(**options)
    return nb.njit(**options)(fn)


def accumulate(acc, t):
    """acc + t element by element (tuples of floats of one length)."""
    return tuple(u + v for u, v in zip(acc, t))


_ADD = {  # the implementation per length, the loop unrolled for numba
    1: lambda acc, t: (acc[0] + t[0],),
    2: lambda acc, t: (acc[0] + t[0], acc[1] + t[1]),
    3: lambda acc, t: (acc[0] + t[0], acc[1] + t[1], acc[2] + t[2]),
    4: lambda acc, t: (acc[0] + t[0], acc[1] + t[1], acc[2] + t[2], acc[3] + t[3]),
    6: lambda acc, t: (acc[0] + t[0], acc[1] + t[1], acc[2] + t[2], acc[3] + t[3],
                       acc[4] + t[4], acc[5] + t[5]),
}


@overload(accumulate, inline="always", jit_options={"fastmath": FAST})
def _accumulate(acc, t):
    n = len(acc)
    if len(t) != n:
        raise nb.core.errors.TypingError(
            f"a pair term returned {len(t)} values for an accumulator of {n}")
    if n not in _ADD:
        raise nb.core.errors.TypingError(
            f"an accumulator of {n} values: the engine adds 1 to 4, or 6")
    return _ADD[n]


@nb.njit(inline="always", fastmath=FAST)
def sweep(term, acc, a, lo, hi, table, args):
    """acc + term(a, table[a, k], k, args) summed over k in [lo, hi): the one loop."""
    for k in range(lo, hi):
        acc = accumulate(acc, term(a, table[a, k], k, args))
    return acc


@nb.njit(inline="always", fastmath=FAST)
def gather(fluid_term, wall_term, acc, a, rows, args):
    """acc + row a's fluid pairs through ``fluid_term``, then its wall pairs through
    ``wall_term`` (the table lists each row's ``first[a]`` fluid neighbours first)."""
    table, counts, first = rows.table, rows.counts, rows.first
    acc = sweep(fluid_term, acc, a, 0, first[a], table, args)
    return sweep(wall_term, acc, a, first[a], counts[a], table, args)


@nb.njit(inline="always", fastmath=FAST)
def gather_fluid(term, acc, a, rows, args):
    """acc + row a's fluid pairs through ``term`` (its wall neighbours left out)."""
    return sweep(term, acc, a, 0, rows.first[a], rows.table, args)


@nb.njit(inline="always", fastmath=FAST)
def gather_row(term, acc, a, rows, args):
    """acc + every pair of row a through one ``term``, fluid and wall neighbours alike."""
    return sweep(term, acc, a, 0, rows.counts[a], rows.table, args)
