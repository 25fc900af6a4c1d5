"""Cell lists and neighbour lists, O(N), periodic along any axis.

A neighbour list is a dense (N, capacity) table of neighbour indices with a count per row
(particle i gathers from row i, so parallel loops never race). Given ``n_first``, each row
lists its neighbours j < n_first first and says how many (``first``): the engine passes the
fluid count, so the pair loops run over fluid and wall neighbours as two plain loops. It follows JAX-MD's split:
:meth:`NeighborList.allocate` sizes it, :meth:`NeighborList.update` refills it in place and
reports overflow as a flag, never silently; ``update`` grows the table and retries.

Searches are circular (radius r). An elliptic support is searched with the circle of its major
semi-axis and then, in :func:`build_elliptic`, the exact test: the pair (a, b) is kept when b
lies inside a's ellipse or a inside b's (the union, so the list stays symmetric).
A list built with a skin stays valid while no particle has moved more than skin / 2.

A run's kernels turn every step, so its list is searched with the circle (valid for any
orientation) and then *refined* to the current ellipses (:meth:`NeighborList.refine`): the
pairs the passes loop over (:attr:`NeighborList.rows`) are those of the circle's table with
b inside a's support or a inside b's, widened by the skin, at the positions the table was
built at. The circle holds about alpha / beta times the ellipses' pairs (their areas' ratio;
measured: docs/decisions.md, issue 14); the passes then sum over the ellipses' pairs only.
The circle's own table (``table``, ``counts``) stays for whoever needs the round
neighbourhood (the orientation strategies, the order diagnostic).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .loop_inputs import Rows
from .space import min_image


@nb.njit(cache=True)
def _grid(x, y, origin, period, radius):
    """Cells of side >= radius along each axis, and the bounds of the open axes."""
    # An open axis spans the particles' extent, so one far-flung particle (a run blowing up)
    # would ask for an absurd number of cells (MemoryError, or an int overflow). Cap the grid at
    # a few cells per particle by merging cells along the longer axis: wider cells stay correct
    # (width >= radius), only slower, and the cap is far above the cell count of any
    # well-behaved particle set.
    limit = 4 * x.size + 64
    lo = np.empty(2)
    ncell = np.empty(2, np.int64)
    width = np.empty(2)
    extent = np.empty(2)
    for k in range(2):
        c = x if k == 0 else y
        if period[k] > 0.0:
            lo[k] = origin[k]
            extent[k] = period[k]
        else:
            lo[k] = c.min() if c.size else 0.0
            extent[k] = (c.max() - lo[k]) if c.size else 0.0
        n = extent[k] / radius if radius > 0 else 1.0
        ncell[k] = max(int(np.floor(n)), 1) if n < limit else limit  # also for inf, NaN
    while ncell[0] * ncell[1] > limit:
        k = 0 if ncell[0] >= ncell[1] else 1
        ncell[k] = max(ncell[k] // 2, 1)
    for k in range(2):
        width[k] = extent[k] / ncell[k] if extent[k] > 0 else 1.0
    return lo, ncell, width


@nb.njit(cache=True)
def _cell_of(x, y, lo, ncell, width, period):
    n = x.size
    cell = np.empty(n, np.int64)
    for i in range(n):
        ix = int(np.floor((x[i] - lo[0]) / width[0]))
        iy = int(np.floor((y[i] - lo[1]) / width[1]))
        # Periodic axes wrap; open axes clamp (a particle beyond the edge still lies within
        # one cell width of its neighbours in the edge cell).
        if period[0] > 0.0:
            ix %= ncell[0]
        ix = min(max(ix, 0), ncell[0] - 1)
        if period[1] > 0.0:
            iy %= ncell[1]
        iy = min(max(iy, 0), ncell[1] - 1)
        cell[i] = ix * ncell[1] + iy
    return cell


@nb.njit(cache=True)
def cell_list(x, y, origin, period, radius):
    """Counting sort of the particles by cell: (order, start, ncell, cell index per particle)."""
    lo, ncell, width = _grid(x, y, origin, period, radius)
    cell = _cell_of(x, y, lo, ncell, width, period)
    nc = ncell[0] * ncell[1]
    start = np.zeros(nc + 1, np.int64)
    for i in range(x.size):
        start[cell[i] + 1] += 1
    for c in range(nc):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(x.size, np.int64)
    for i in range(x.size):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, start, ncell, cell


@nb.njit(cache=True, inline="always")
def _axis_span(n):
    """Neighbour-cell offsets along an axis: -1..1, or every cell when there are fewer than 3."""
    if n >= 3:
        return -1, 2, False
    return 0, n, True


@nb.njit(cache=True, inline="always")
def _neighbour_cell(d, c, n, every, period):
    """Cell c + d along an axis of n cells (d itself when ``every``): (index, in the grid,
    wrapped). An open axis has no cells beyond its edges; a periodic one wraps."""
    u = d if every else c + d
    if 0 <= u < n:
        return u, True, False
    if period <= 0.0:
        return u, False, False
    return u % n, True, True


@nb.njit(cache=True)
def _stencil_runs(cx, cy, ncell, period, start, lo, hi):
    """The cells around (cx, cy) as runs [lo, hi) of the cell-sorted order, in (dx, dy) order.

    Returns (number of runs, plain): ``plain`` is True when no run wraps around a periodic
    axis and every periodic axis has 4 or more cells, so that r_a - r_b is already the minimum
    image for every candidate (|r| < 2 cell widths <= period / 2). Contiguous runs are merged.
    """
    ax0, ax1, axall = _axis_span(ncell[0])
    ay0, ay1, ayall = _axis_span(ncell[1])
    plain = ((period[0] <= 0.0 or ncell[0] >= 4) and (period[1] <= 0.0 or ncell[1] >= 4))
    nr = 0
    for dx in range(ax0, ax1):
        ux, inside_x, wrapped_x = _neighbour_cell(dx, cx, ncell[0], axall, period[0])
        if not inside_x:
            continue
        plain = plain and not wrapped_x
        for dy in range(ay0, ay1):
            uy, inside_y, wrapped_y = _neighbour_cell(dy, cy, ncell[1], ayall, period[1])
            if not inside_y:
                continue
            plain = plain and not wrapped_y
            c = ux * ncell[1] + uy
            if start[c + 1] == start[c]:
                continue
            if nr > 0 and hi[nr - 1] == start[c]:
                hi[nr - 1] = start[c + 1]
            else:
                lo[nr] = start[c]
                hi[nr] = start[c + 1]
                nr += 1
    return nr, plain


@nb.njit(cache=True, parallel=True)
def _fill(x, y, period, radius, order, start, ncell, table, counts, first, n_first,
          tensor, g00, g01, g10, g11, qmax):
    """Fill each particle's row; return the largest row length found (overflow if > capacity).

    Cell by cell (in parallel over columns of cells): the candidates of the 3x3 stencil are
    gathered once into contiguous buffers, then each particle of the cell keeps those within
    the radius. A row lists its neighbours j < n_first first (``first[i]`` of them), then the
    others; each group in cell order, and within a cell in index order, whichever path a cell
    takes, so a table is the same for the same particles.
    """
    cap = table.shape[1]
    r2 = radius * radius
    q2 = qmax * qmax
    nc = ncell[0] * ncell[1]
    most = 0
    for c in range(nc):
        most = max(most, start[c + 1] - start[c])
    width = 9 * most + 1
    longest = np.zeros(ncell[0], np.int64)
    for cx in nb.prange(ncell[0]):
        lo = np.empty(9, np.int64)
        hi = np.empty(9, np.int64)
        bx = np.empty(width)
        by = np.empty(width)
        bj = np.empty(width, np.int64)
        row = np.empty(width, np.int64)
        col_most = 0
        for cy in range(ncell[1]):
            c = cx * ncell[1] + cy
            if start[c] == start[c + 1]:
                continue
            nr, plain = _stencil_runs(cx, cy, ncell, period, start, lo, hi)
            nb_ = 0
            for r in range(nr):
                for s in range(lo[r], hi[r]):
                    j = order[s]
                    bx[nb_] = x[j]
                    by[nb_] = y[j]
                    bj[nb_] = j
                    nb_ += 1
            for si in range(start[c], start[c + 1]):
                i = order[si]
                if plain and not tensor:
                    k = _keep_plain(x[i], y[i], bx, by, bj, nb_, i, r2, row)
                else:
                    k = _keep(x[i], y[i], bx, by, bj, nb_, i, r2, period, row,
                              tensor, g00, g01, g10, g11, q2)
                counts[i] = min(k, cap)
                first[i] = _split_row(table, i, row, k, n_first, cap)
                col_most = max(col_most, k)
        longest[cx] = col_most
    return longest.max() if ncell[0] else 0


@nb.njit(cache=True, inline="always")
def _split_row(table, i, row, k, n_first, cap):
    """Copy row[:k] into table row i, entries < n_first first; returns how many those are."""
    kk = 0
    for t in range(k):
        if row[t] < n_first:
            if kk < cap:
                table[i, kk] = row[t]
            kk += 1
    n_lo = min(kk, cap)
    for t in range(k):
        if row[t] >= n_first:
            if kk < cap:
                table[i, kk] = row[t]
            kk += 1
    return n_lo


@nb.njit(cache=True, inline="always")
def _keep_plain(xi, yi, bx, by, bj, nb_, i, r2, row):
    """Candidates within the radius, without a branch (the loop vectorises): the hot path."""
    k = 0
    for t in range(nb_):
        rx = xi - bx[t]
        ry = yi - by[t]
        row[k] = bj[t]
        k += np.int64((rx * rx + ry * ry < r2) & (bj[t] != i))
    return k


@nb.njit(cache=True, inline="always")
def _keep(xi, yi, bx, by, bj, nb_, i, r2, period, row, tensor, g00, g01, g10, g11, q2):
    """Candidates within the radius under the minimum image, and inside either ellipse."""
    k = 0
    for t in range(nb_):
        j = bj[t]
        if j == i:
            continue
        rx = min_image(xi - bx[t], period[0])
        ry = min_image(yi - by[t], period[1])
        if rx * rx + ry * ry >= r2:
            continue
        if tensor:
            ui = g00[i] * rx + g01[i] * ry
            vi = g10[i] * rx + g11[i] * ry
            uj = g00[j] * rx + g01[j] * ry
            vj = g10[j] * rx + g11[j] * ry
            if ui * ui + vi * vi >= q2 and uj * uj + vj * vj >= q2:
                continue
        row[k] = j
        k += 1
    return k


@nb.njit(cache=True, inline="always")
def _near_image(d, period):
    """The minimum image of a displacement between two particles in the box (|d| < period),
    by selects: space.min_image's division and rounding cost the refinement half its time."""
    if period <= 0.0:
        return d
    half = 0.5 * period
    return d - period if d > half else (d + period if d < -half else d)


@nb.njit(cache=True, parallel=True)
def _refine(table, counts, first, x, y, period, g00, g01, g10, g11, qcut, out, out_counts,
            out_first):
    """The rows of (table, counts, first) with the pairs inside either |G r| < qcut, in order."""
    q2 = qcut * qcut
    px, py = period[0], period[1]
    for a in nb.prange(counts.size):
        k = 0
        kf = 0
        for t in range(counts[a]):
            b = table[a, t]
            rx = _near_image(x[a] - x[b], px)
            ry = _near_image(y[a] - y[b], py)
            ua = g00[a] * rx + g01[a] * ry
            va = g10[a] * rx + g11[a] * ry
            ub = g00[b] * rx + g01[b] * ry
            vb = g10[b] * rx + g11[b] * ry
            keep = np.int64((ua * ua + va * va < q2) | (ub * ub + vb * vb < q2))
            out[a, k] = b
            k += keep
            kf += keep if t < first[a] else 0
        out_counts[a] = k
        out_first[a] = kf


class NeighborList:
    """A reusable neighbour list: allocate once, update as particles move."""

    def __init__(self, radius: float, skin: float = 0.0, capacity: int = 0, slack: float = 1.25,
                 n_first: int | None = None):
        self.radius = float(radius)
        self.skin = float(skin)
        self.slack = slack
        # Rows list neighbours j < n_first first (first[i] of them): the engine passes the
        # fluid count, so that the pair loops treat fluid and wall neighbours in two plain
        # loops instead of testing each neighbour. None: no split (first == counts).
        self.n_first = n_first
        self.table = np.zeros((0, max(capacity, 1)), np.int32)
        self.counts = np.zeros(0, np.int32)
        self.first = np.zeros(0, np.int32)
        self.ref_x = self.ref_y = None
        self.n_builds = 0
        self.overflowed = 0  # how often a fill overflowed and the table had to grow
        self._shape = None  # (G00, G01, G10, G11, qcut) of refine(), or None: rows = the circle's
        self._refined = None

    @property
    def cutoff(self) -> float:
        return self.radius + self.skin

    @property
    def rebuild_shift(self) -> float:
        """The list stays valid while no particle has moved more than this from where it was
        built (half the skin: two particles closing in from both sides); the one rule, which
        :meth:`update` and the compiled corrector (``corrector_iterations``) both apply."""
        return 0.5 * self.skin

    @property
    def rows(self) -> Rows:
        """(table, counts, first), as the compiled passes take them: the refined rows once
        :meth:`refine` has been given the supports, else the circle's."""
        if self._refined is not None:
            return self._refined
        return Rows(self.table, self.counts, self.first)

    def refine(self, g00, g01, g10, g11, support: float, min_scale: float) -> None:
        """Keep in :attr:`rows` only the pairs (a, b) with |G_a r_ab| or |G_b r_ab| below
        ``support`` + skin / ``min_scale``, r_ab at the table's positions; again after every
        rebuild, until the next call. The widening keeps every pair that can come within a
        support while the table is valid: the pair's separation then changes by at most the
        skin (each particle moves at most skin / 2), and |G d| <= |d| / min_scale for the
        smallest axis scale. The arrays are read, not copied: call again when they change.
        """
        self._shape = (g00, g01, g10, g11, support + self.skin / min_scale)
        self._apply_shape()

    def _apply_shape(self) -> None:
        if self._shape is None or self.ref_x is None:
            return
        if self._refined is None or self._refined.table.shape != self.table.shape:
            self._refined = Rows(np.empty_like(self.table), np.empty_like(self.counts),
                                 np.empty_like(self.first))
        _refine(self.table, self.counts, self.first, self.ref_x, self.ref_y, self._period,
                *self._shape, *self._refined)

    def allocate(self, x, y, origin, period, tensor=None, qmax=0.0) -> "NeighborList":
        """Size the table from the particles as they are now (the slack absorbs later growth)."""
        self.table = np.zeros((x.size, max(self.table.shape[1], 1)), np.int32)
        self.counts = np.zeros(x.size, np.int32)
        self.first = np.zeros(x.size, np.int32)
        self.update(x, y, origin, period, tensor, qmax, force=True)
        cap = int(np.ceil(self.counts.max(initial=1) * self.slack)) + 2
        if cap > self.table.shape[1]:
            self.table = np.zeros((x.size, cap), np.int32)
            self.update(x, y, origin, period, tensor, qmax, force=True)
        return self

    def needs_update(self, x, y, period) -> bool:
        if self.ref_x is None or self.ref_x.size != x.size:
            return True
        if self.skin <= 0.0:
            return True
        return _max_shift(x, y, self.ref_x, self.ref_y, period) > self.rebuild_shift

    def update(self, x, y, origin, period, tensor=None, qmax=0.0, force=False) -> bool:
        """Rebuild if needed; returns True when it rebuilt. Overflow grows the table and refills."""
        if not force and not self.needs_update(x, y, period):
            return False
        if self.table.shape[0] != x.size:
            self.table = np.zeros((x.size, self.table.shape[1]), np.int32)
            self.counts = np.zeros(x.size, np.int32)
            self.first = np.zeros(x.size, np.int32)
        n_first = x.size if self.n_first is None else self.n_first
        use_g = tensor is not None
        g = tensor if use_g else (np.zeros(1),) * 4
        order, start, ncell, _ = cell_list(x, y, origin, period, self.cutoff)
        while True:
            longest = _fill(x, y, period, self.cutoff, order, start, ncell, self.table,
                            self.counts, self.first, n_first, use_g, g[0], g[1], g[2], g[3],
                            qmax)
            if longest <= self.table.shape[1]:
                break
            self.overflowed += 1
            self.table = np.zeros((x.size, int(longest * self.slack) + 2), np.int32)
        self.ref_x, self.ref_y = x.copy(), y.copy()
        self._period = np.asarray(period, float)
        self.n_builds += 1
        self._apply_shape()
        return True

    def pairs(self) -> set[tuple[int, int]]:
        """The ordered pairs (i, j) as a Python set: for tests and small diagnostics only."""
        return {(i, int(j)) for i in range(self.counts.size)
                for j in self.table[i, : self.counts[i]]}


@nb.njit(cache=True)
def _max_shift(x, y, x0, y0, period):
    m = 0.0
    for i in range(x.size):
        dx = min_image(x[i] - x0[i], period[0])
        dy = min_image(y[i] - y0[i], period[1])
        m = max(m, dx * dx + dy * dy)
    return np.sqrt(m)


def build(x, y, origin, period, radius, n_first=None) -> NeighborList:
    """A one-shot circular neighbour list of the given radius (rows split at ``n_first``)."""
    return NeighborList(radius, n_first=n_first).allocate(np.asarray(x, float), np.asarray(y, float),
                                         np.asarray(origin, float), np.asarray(period, float))


def build_elliptic(x, y, origin, period, g00, g01, g10, g11, qmax, radius) -> NeighborList:
    """A one-shot list for per-particle elliptic supports |G r| < qmax (union of both ellipses).

    ``radius`` must be at least the largest semi-axis of any support (qmax times the largest
    axis scale), so that the circular pre-search misses no pair.
    """
    tensor = tuple(np.asarray(a, float) for a in (g00, g01, g10, g11))
    return NeighborList(radius).allocate(np.asarray(x, float), np.asarray(y, float),
                                         np.asarray(origin, float), np.asarray(period, float),
                                         tensor, float(qmax))
