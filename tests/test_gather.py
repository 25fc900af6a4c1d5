"""The engine's pair loop (sphlab.engine.gather) against brute-force sums in Python: which pairs
each term sees, in which order, what the accumulator adds, and that a term of the wrong length is
refused while compiling, not summed."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest

from sphlab.engine.gather import gather, gather_fluid, gather_row, pair_term
from sphlab.loop_inputs import Rows


@nb.njit
def _tagged(a, b, k, args):
    """(b, k, a tag of the order of the calls): distinguishes every pair and its position."""
    x, = args
    return float(b), float(k), x[b] * (k + 1.0)


@pair_term
def _walls(a, b, k, args):  # compiled as the engine's terms are
    x, = args
    return -float(b), 1000.0 * k, x[a]


@pair_term(inline=True)
def _one(a, b, k, args):
    return (args[0][b],)


@pair_term
def _six(a, b, k, args):
    return 1.0, float(b), float(k), args[0][b], -1.0, 0.5


@nb.njit
def _lengths(rows, x, n):
    out = np.empty((n, 7))
    for a in range(n):
        out[a, 0] = gather_row(_one, (0.0,), a, rows, (x,))[0]
        out[a, 1:] = np.array(gather_row(_six, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), a, rows, (x,)))
    return out


def test_accumulators_of_one_and_six_values_sum_every_pair():
    rng = np.random.default_rng(4)
    n = 30
    rows, x = _rows(n, rng), rng.standard_normal(n)
    got = _lengths(rows, x, n)
    for a in range(n):
        c, row = rows.counts[a], rows.table[a]
        one = 0.0
        six = [0.0] * 6
        for k in range(c):
            one += x[row[k]]
            six = [u + v for u, v in zip(six, (1.0, float(row[k]), float(k), x[row[k]], -1.0,
                                               0.5))]
        assert got[a].tolist() == [one, *six]


@nb.njit
def _all_three(rows, x, n):
    out = np.empty((3, n, 3))
    for a in range(n):
        out[0, a] = np.array(gather(_tagged, _walls, (0.5, 0.0, 0.0), a, rows, (x,)))
        out[1, a] = np.array(gather_fluid(_tagged, (0.0, 0.0, 0.0), a, rows, (x,)))
        out[2, a] = np.array(gather_row(_tagged, (0.0, 0.0, 0.0), a, rows, (x,)))
    return out


def _rows(n, rng):
    counts = rng.integers(0, 7, n)
    first = np.array([rng.integers(0, c + 1) for c in counts])
    table = rng.integers(0, n, (n, 7))
    return Rows(table, counts, first)


def test_each_term_sees_its_part_of_the_row_once_in_order():
    rng = np.random.default_rng(3)
    n = 40
    rows, x = _rows(n, rng), rng.standard_normal(40)
    got = _all_three(rows, x, n)
    for a in range(n):
        f, c = rows.first[a], rows.counts[a]
        fluid = [(float(rows.table[a, k]), float(k), x[rows.table[a, k]] * (k + 1.0))
                 for k in range(f)]
        walls = [(-float(rows.table[a, k]), 1000.0 * k, x[a]) for k in range(f, c)]
        every = [(float(rows.table[a, k]), float(k), x[rows.table[a, k]] * (k + 1.0))
                 for k in range(c)]
        for out, start, terms in ((got[0, a], (0.5, 0.0, 0.0), fluid + walls),
                                  (got[1, a], (0.0, 0.0, 0.0), fluid),
                                  (got[2, a], (0.0, 0.0, 0.0), every)):
            want = list(start)
            for t in terms:  # the same order of additions: equal to the last bit
                want = [u + v for u, v in zip(want, t)]
            assert out.tolist() == want


@nb.njit
def _two(a, b, k, args):
    return 1.0, 2.0


def test_a_term_of_another_length_than_the_accumulator_is_refused_while_compiling():
    @nb.njit
    def bad(rows):
        return gather_row(_two, (0.0, 0.0, 0.0), 0, rows, ())

    rows = Rows(np.zeros((1, 1), np.int64), np.ones(1, np.int64), np.ones(1, np.int64))
    with pytest.raises(nb.core.errors.TypingError,
                       match="returned 2 values for an accumulator of 3"):
        bad(rows)
