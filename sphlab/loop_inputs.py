"""The read-only inputs of the compiled loops, as named tuples: a loop reads ``props.m`` and
``rows.counts``, not ``props[0]`` and ``rows[1]``. numba types a named tuple by its fields, so a
loop compiled for these serves every run, and one built by hand (a test, a benchmark) must use
them too. Outputs are never fields: numba may lose writes through arrays unpacked from a tuple
in a ``parallel=True`` loop (numba issue 5872).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Kern(NamedTuple):
    """The kernel geometry (:attr:`sphlab.state.State.kern`): ``iso`` tells the pair
    symmetrisation that W(r; G_a) = W(r; G_b) for every pair (one evaluation serves both),
    ``sdet`` is sigma det G, and G = [[g00, g01], [g10, g11]] per particle."""
    iso: bool
    sdet: np.ndarray
    g00: np.ndarray
    g01: np.ndarray
    g10: np.ndarray
    g11: np.ndarray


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
