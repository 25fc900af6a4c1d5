"""The read-only inputs of the compiled loops, as named tuples: a loop reads ``props.m`` and
``rows.counts``, not ``props[0]`` and ``rows[1]``. numba types a named tuple by its class and
its fields' types, so a loop compiled for these serves every run (a OneKern and a Kern each have
their own copy), and one built by hand (a test, a benchmark) must use them too. Outputs are
never fields: numba may lose writes through arrays unpacked from a tuple in a ``parallel=True``
loop (numba issue 5872).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba.extending import overload


class Kern(NamedTuple):
    """The kernel geometry (:attr:`sphlab.state.State.kern`): ``sdet`` is sigma det G and
    G = [[g00, g01], [g10, g11]] per particle. Its type says how a pair's kernel is made
    (:func:`single_kernel`): a ``Kern`` symmetrises the two particles' kernels; a
    :class:`OneKern` (same fields) is one whose particles share one kernel, evaluated once.
    Build it with :meth:`of`."""
    sdet: np.ndarray
    g00: np.ndarray
    g01: np.ndarray
    g10: np.ndarray
    g11: np.ndarray

    @classmethod
    def of(cls, iso: bool, sdet, g00, g01, g10, g11) -> "Kern":
        """The geometry for the loops: a :class:`OneKern` when ``iso`` (W(r; G_a) = W(r; G_b)
        for every pair: a circular kernel, or one G for every particle), else a Kern."""
        return (OneKern if iso else Kern)(sdet, g00, g01, g10, g11)


class OneKern(Kern):
    """A :class:`Kern` whose particles share one kernel. numba types it apart from a Kern,
    so :func:`single_kernel` is a constant in every loop compiled for either, and no pair sum
    branches on it: with a run-time flag in the inner loop, LLVM neither unswitched nor
    vectorised the sums (docs/performance.md)."""
    __slots__ = ()


def single_kernel(kern) -> bool:
    """Whether one kernel evaluation serves both particles of every pair: a compile-time
    constant of ``kern``'s type (True for a :class:`OneKern`)."""
    return isinstance(kern, OneKern)


@overload(single_kernel)
def _single_kernel(kern):
    cls = getattr(kern, "instance_class", None)
    one = isinstance(cls, type) and issubclass(cls, OneKern)
    return lambda kern: one


class Rows(NamedTuple):
    """The neighbour table (:attr:`sphlab.neighbors.NeighborList.rows`): row a lists
    ``counts[a]`` neighbours in ``table[a]``, its ``first[a]`` fluid neighbours first."""
    table: np.ndarray
    counts: np.ndarray
    first: np.ndarray


class Props(NamedTuple):
    """The per-particle constants (:attr:`sphlab.state.State.props`): mass, the wall normal,
    the kind and no-slip flags, and the wall's curvature (:mod:`sphlab.walls.surface`)."""
    m: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    kind: np.ndarray
    noslip: np.ndarray
    curv: np.ndarray
