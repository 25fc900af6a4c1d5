"""Neighbour search against brute force: the exact set of ordered pairs, every geometry.

The reference is all N^2 pairs in numpy under the minimum-image convention, with the same
strict inequality (distance < radius) as the cell search. Any lost or extra pair fails.
"""

from __future__ import annotations

import numpy as np
import pytest

from sphlab.kernels.tensor import tensor_arrays
from sphlab.neighbors import NeighborList, build, build_elliptic, cell_list

LO = (-1.5, 2.0)
SIZE = (7.3, 5.1)
RADIUS = 1.0


def displacements(x, y, period):
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    if period[0] > 0:
        dx = dx - period[0] * np.rint(dx / period[0])
    if period[1] > 0:
        dy = dy - period[1] * np.rint(dy / period[1])
    return dx, dy


def as_pairs(mask) -> set[tuple[int, int]]:
    np.fill_diagonal(mask, False)
    i, j = np.nonzero(mask)
    return set(zip(i.tolist(), j.tolist()))


def brute_pairs(x, y, period, radius) -> set[tuple[int, int]]:
    dx, dy = displacements(x, y, period)
    return as_pairs(dx * dx + dy * dy < radius * radius)


def brute_elliptic(x, y, period, g, qmax) -> set[tuple[int, int]]:
    """Pairs (i, j) with |G_i r| < qmax or |G_j r| < qmax, r = r_i - r_j (minimum image)."""
    g00, g01, g10, g11 = g
    rx, ry = displacements(x, y, period)
    ui = g00[:, None] * rx + g01[:, None] * ry
    vi = g10[:, None] * rx + g11[:, None] * ry
    uj = g00[None, :] * rx + g01[None, :] * ry
    vj = g10[None, :] * rx + g11[None, :] * ry
    q2 = qmax * qmax
    return as_pairs((ui * ui + vi * vi < q2) | (uj * uj + vj * vj < q2))


def assert_exact(nl, ref):
    """The list holds exactly the reference pairs, each once (sets alone would hide repeats)."""
    assert nl.pairs() == ref
    assert int(nl.counts.sum()) == len(ref)


def period_of(periodic, size=SIZE):
    return np.array([size[k] if periodic[k] else 0.0 for k in range(2)])


def random_particles(n, seed, lo=LO, size=SIZE):
    rng = np.random.default_rng(seed)
    return lo[0] + size[0] * rng.random(n), lo[1] + size[1] * rng.random(n)


PERIODICITY = [(False, False), (True, False), (False, True), (True, True)]
PERIODIC_IDS = ["open", "periodic-x", "periodic-y", "periodic-xy"]


@pytest.mark.parametrize("periodic", PERIODICITY, ids=PERIODIC_IDS)
@pytest.mark.parametrize("n,seed", [(2, 0), (60, 1), (700, 2)])
def test_random_matches_brute_force(periodic, n, seed):
    x, y = random_particles(n, seed)
    period = period_of(periodic)
    ref = brute_pairs(x, y, period, RADIUS)
    nl = build(x, y, LO, period, RADIUS)
    assert_exact(nl, ref)
    if n > 100:
        assert len(ref) > 10 * n  # the case is not vacuous
    # Every row is duplicate-free and never holds the particle itself.
    for i in range(n):
        row = nl.table[i, : nl.counts[i]]
        assert len(set(row.tolist())) == row.size
        assert i not in row


@pytest.mark.parametrize("periodic", PERIODICITY, ids=PERIODIC_IDS)
@pytest.mark.parametrize("n_first", [0, 1, 250, 699, 700])
def test_split_rows_list_the_first_particles_first(periodic, n_first):
    """With n_first, each row holds the same neighbours, those below n_first first (the
    engine's fluid-then-wall split), each group in the order of the unsplit row."""
    x, y = random_particles(700, 4)
    period = period_of(periodic)
    plain = build(x, y, LO, period, RADIUS)
    split = build(x, y, LO, period, RADIUS, n_first=n_first)
    assert_exact(split, brute_pairs(x, y, period, RADIUS))
    assert np.array_equal(plain.first, plain.counts)  # no split: every neighbour is "first"
    for i in range(x.size):
        row, k = split.table[i, : split.counts[i]], split.first[i]
        ref = plain.table[i, : plain.counts[i]]
        assert np.all(row[:k] < n_first) and np.all(row[k:] >= n_first)
        assert np.array_equal(row[:k], ref[ref < n_first])
        assert np.array_equal(row[k:], ref[ref >= n_first])


@pytest.mark.parametrize("periodic", PERIODICITY[1:], ids=PERIODIC_IDS[1:])
def test_periodic_pairs_exist_across_edges(periodic):
    """The periodic cases must find pairs that only the minimum image makes neighbours."""
    x, y = random_particles(700, 3)
    period = period_of(periodic)
    open_pairs = brute_pairs(x, y, (0.0, 0.0), RADIUS)
    nl = build(x, y, LO, period, RADIUS)
    assert nl.pairs() - open_pairs  # wrap-around pairs were found ...
    assert_exact(nl, brute_pairs(x, y, period, RADIUS))  # ... and exactly the right ones


@pytest.mark.parametrize("periodic", PERIODICITY[1:], ids=PERIODIC_IDS[1:])
def test_particles_on_and_near_periodic_edges(periodic):
    lo, hi = np.array(LO), np.array(LO) + np.array(SIZE)
    rng = np.random.default_rng(4)
    n = 200
    x, y = random_particles(n, 5)
    edge_values = []
    for k in range(2):
        if periodic[k]:
            edge_values.append(np.array([lo[k], lo[k] + 1e-12, hi[k] - 1e-12,
                                         np.nextafter(hi[k], lo[k]), hi[k] - 1e-15 * SIZE[k]]))
    edge = []
    for k, vals in zip([k for k in range(2) if periodic[k]], edge_values):
        for v in vals:
            for _ in range(4):
                p = [lo[0] + SIZE[0] * rng.random(), lo[1] + SIZE[1] * rng.random()]
                p[k] = v
                edge.append(p)
    if periodic[0] and periodic[1]:  # the corners, where all four images meet
        for vx in edge_values[0]:
            for vy in edge_values[1]:
                edge.append([vx, vy])
    edge = np.array(edge)
    x = np.concatenate([x, edge[:, 0]])
    y = np.concatenate([y, edge[:, 1]])
    for k in range(2):
        if periodic[k]:
            c = x if k == 0 else y
            assert c.min() >= lo[k] and c.max() < hi[k]
    period = period_of(periodic)
    nl = build(x, y, LO, period, RADIUS)
    ref = brute_pairs(x, y, period, RADIUS)
    assert_exact(nl, ref)
    # Pairs through the edge: a point at lo and its twin just below hi, same other coordinate.
    k = 0 if periodic[0] else 1
    twin = np.array([[lo[0] + 0.5 * SIZE[0], lo[1] + 0.5 * SIZE[1]]] * 2)
    twin[0, k], twin[1, k] = lo[k], np.nextafter(hi[k], lo[k])
    x2, y2 = np.concatenate([x, twin[:, 0]]), np.concatenate([y, twin[:, 1]])
    nl2 = build(x2, y2, LO, period, RADIUS)
    assert_exact(nl2, brute_pairs(x2, y2, period, RADIUS))
    assert (x2.size - 2, x2.size - 1) in nl2.pairs()
    # The corner points (both coordinates on an edge) are all mutual neighbours.
    if periodic[0] and periodic[1]:
        m = len(edge_values[0]) * len(edge_values[1])
        corner = range(x.size - m, x.size)
        pairs = nl.pairs()
        assert all((a, b) in pairs for a in corner for b in corner if a != b)


@pytest.mark.parametrize("ncells", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("axis", [0, 1])
def test_narrow_periodic_axis(ncells, axis):
    """A periodic axis only a few cells wide: all of its cells are searched, none twice.

    One cell (radius <= period < 2 radius) is below the minimum image's validity: a pair can then
    be neighbours through two images, and the list holds the nearest only, like the reference.
    """
    size = list(SIZE)
    size[axis] = RADIUS * (ncells + 0.37) if ncells > 1 else 1.5 * RADIUS
    if ncells > 1:
        assert size[axis] >= 2 * RADIUS  # the regime the minimum image is valid in
    periodic = [True, True]
    periodic[1 - axis] = False
    x, y = random_particles(300, 10 + ncells, size=size)
    period = period_of(periodic, size)
    _, _, ncell, _ = cell_list(x, y, np.array(LO), period, RADIUS)
    assert ncell[axis] == ncells
    nl = build(x, y, LO, period, RADIUS)
    assert_exact(nl, brute_pairs(x, y, period, RADIUS))


@pytest.mark.parametrize("ncells", [2, 3, 4])
def test_period_exactly_a_multiple_of_the_radius(ncells):
    """Period = k * radius exactly and a lattice on the cell boundaries (distances equal to r)."""
    r = 0.7
    period = np.array([ncells * r, ncells * r])
    k = np.arange(2 * ncells)
    gx, gy = np.meshgrid(LO[0] + k * (r / 2), LO[1] + k * (r / 2), indexing="ij")
    x, y = gx.ravel(), gy.ravel()
    nl = build(x, y, LO, period, r)
    assert_exact(nl, brute_pairs(x, y, period, r))


@pytest.mark.parametrize("periodic", PERIODICITY, ids=PERIODIC_IDS)
def test_clustered_particles_empty_cells(periodic):
    """Two tight clusters in a large box: most cells are empty."""
    rng = np.random.default_rng(6)
    size = (40.0, 30.0)
    centres = np.array([[LO[0] + 0.3, LO[1] + 0.4], [LO[0] + 25.0, LO[1] + 29.5]])
    pts = np.concatenate([c + 0.8 * rng.standard_normal((150, 2)) for c in centres])
    lo = np.array(LO)
    period = period_of(periodic, size)
    for k in range(2):  # keep periodic coordinates inside [lo, hi)
        if periodic[k]:
            pts[:, k] = lo[k] + np.mod(pts[:, k] - lo[k], size[k])
    x, y = pts[:, 0].copy(), pts[:, 1].copy()
    order, start, ncell, cell = cell_list(x, y, lo, period, RADIUS)
    assert (np.diff(start) == 0).sum() > 0.5 * ncell[0] * ncell[1]
    nl = build(x, y, LO, period, RADIUS)
    assert_exact(nl, brute_pairs(x, y, period, RADIUS))


def test_far_outlier_on_an_open_axis():
    """One far-flung particle (a run blowing up) must neither exhaust memory nor lose pairs."""
    x, y = random_particles(300, 7)
    x[0], y[0] = 1.0e9, -3.0e8
    x[1], y[1] = 1.0e9 + 0.5, -3.0e8  # a neighbour out there too
    for period in [(0.0, 0.0), (SIZE[0], 0.0)]:
        xx = x.copy()
        if period[0]:
            xx[:2] = LO[0] + np.array([0.1, 0.6])  # the periodic axis stays in the box
        nl = build(xx, y, LO, np.array(period), RADIUS)
        ref = brute_pairs(xx, y, np.array(period), RADIUS)
        assert_exact(nl, ref)
        assert (0, 1) in ref


@pytest.mark.parametrize("n", [0, 1])
def test_degenerate_sizes(n):
    x, y = random_particles(n, 8)
    nl = build(x, y, LO, period_of((True, False)), RADIUS)
    assert_exact(nl, set())
    assert nl.counts.size == n


def test_coincident_particles_open_domain():
    """All particles on one point: zero extent on both open axes."""
    x = np.full(5, 0.25)
    y = np.full(5, -1.0)
    nl = build(x, y, LO, (0.0, 0.0), RADIUS)
    assert_exact(nl, {(i, j) for i in range(5) for j in range(5) if i != j})


def test_cell_list_is_a_counting_sort():
    x, y = random_particles(500, 9)
    period = period_of((True, False))
    order, start, ncell, cell = cell_list(x, y, np.array(LO), period, RADIUS)
    assert sorted(order.tolist()) == list(range(x.size))
    assert start[0] == 0 and start[-1] == x.size and np.all(np.diff(start) >= 0)
    for c in range(ncell[0] * ncell[1]):
        assert np.all(cell[order[start[c]:start[c + 1]]] == c)
    # Cells are at least a radius wide: periodic x from the period, open y from the extent.
    assert ncell[0] == int(SIZE[0] // RADIUS)
    assert ncell[1] == int((y.max() - y.min()) // RADIUS)


@pytest.mark.parametrize("periodic", PERIODICITY, ids=PERIODIC_IDS)
def test_symmetry(periodic):
    x, y = random_particles(500, 11)
    pairs = build(x, y, LO, period_of(periodic), RADIUS).pairs()
    assert pairs == {(j, i) for i, j in pairs}


# ---------------------------------------------------------------------------------------------
# Elliptic supports


@pytest.mark.parametrize("periodic", PERIODICITY, ids=PERIODIC_IDS)
@pytest.mark.parametrize("a,b", [(1.4, 0.7), (1.0, 1.0), (2.0, 0.5)])
def test_elliptic_matches_union_of_ellipses(periodic, a, b):
    qmax = 2.0
    # A wider box so that the major axes (qmax * a) leave room for the minimum image.
    size = (4.5 * qmax * a, 3.3 * qmax * a)
    x, y = random_particles(600, 12, size=size)
    rng = np.random.default_rng(13)
    theta = rng.uniform(-np.pi, np.pi, x.size)
    g = tensor_arrays(theta, a, b)
    period = period_of(periodic, size)
    nl = build_elliptic(x, y, LO, period, *g, qmax, qmax * max(a, b))
    ref = brute_elliptic(x, y, period, g, qmax)
    assert_exact(nl, ref)
    assert ref == {(j, i) for i, j in ref}
    if a != b:
        # Not vacuous: fewer pairs than the circle of the major semi-axis, and some pairs are
        # kept only because one of the two ellipses holds the other particle.
        circle = brute_pairs(x, y, period, qmax * a)
        assert len(ref) < 0.8 * len(circle)
        g00, g01, g10, g11 = g
        rx, ry = displacements(x, y, period)
        qi2 = ((g00[:, None] * rx + g01[:, None] * ry) ** 2
               + (g10[:, None] * rx + g11[:, None] * ry) ** 2)
        only_i = as_pairs((qi2 < qmax ** 2) & (qi2.T >= qmax ** 2))
        assert only_i and only_i <= ref


def test_elliptic_mixed_axis_scales():
    """Particles with different (a, b): the search radius is the largest major semi-axis."""
    qmax = 2.0
    size = (14.0, 11.0)
    x, y = random_particles(500, 14, size=size)
    rng = np.random.default_rng(15)
    theta = rng.uniform(0, np.pi, x.size)
    half = x.size // 2
    g1 = tensor_arrays(theta[:half], 1.6, 0.6)
    g2 = tensor_arrays(theta[half:], 1.0, 1.0)
    g = tuple(np.concatenate([p, q]) for p, q in zip(g1, g2))
    period = period_of((True, True), size)
    nl = build_elliptic(x, y, LO, period, *g, qmax, qmax * 1.6)
    assert_exact(nl, brute_elliptic(x, y, period, g, qmax))


# ---------------------------------------------------------------------------------------------
# The reusable list: growth, skin


@pytest.mark.parametrize("periodic", [(True, False), (False, False)], ids=["periodic-x", "open"])
def test_overflow_grows_the_table(periodic):
    period = period_of(periodic)
    # Spread out first: the table is sized for about 25 neighbours a particle.
    xs, ys = random_particles(300, 16)
    nl = NeighborList(RADIUS, capacity=1, slack=1.0)
    nl.allocate(xs, ys, LO, period)
    assert_exact(nl, brute_pairs(xs, ys, period, RADIUS))
    cap0 = nl.table.shape[1]
    # Cluster: every particle in a disc of radius 0.3, all mutual neighbours.
    rng = np.random.default_rng(17)
    ang, rad = rng.uniform(0, 2 * np.pi, 300), 0.3 * np.sqrt(rng.random(300))
    xc = LO[0] + 3.0 + rad * np.cos(ang)
    yc = LO[1] + 2.0 + rad * np.sin(ang)
    assert nl.update(xc, yc, LO, period)
    assert nl.overflowed >= 1
    assert nl.table.shape[1] >= 299 > cap0
    assert_exact(nl, brute_pairs(xc, yc, period, RADIUS))
    assert np.all(nl.counts == 299)


def test_allocate_with_tiny_capacity_is_exact():
    x, y = random_particles(400, 18)
    period = period_of((True, True))
    nl = NeighborList(RADIUS, capacity=1).allocate(x, y, LO, period)
    assert_exact(nl, brute_pairs(x, y, period, RADIUS))
    assert nl.table.shape[1] >= nl.counts.max()


def test_particle_count_change_rebuilds():
    x, y = random_particles(200, 19)
    period = period_of((True, False))
    nl = NeighborList(RADIUS, skin=0.5).allocate(x, y, LO, period)
    x2, y2 = random_particles(260, 20)
    assert nl.needs_update(x2, y2, period)
    assert nl.update(x2, y2, LO, period)
    assert_exact(nl, brute_pairs(x2, y2, period, RADIUS + 0.5))


def test_skin_needs_update():
    skin = 0.4
    period = period_of((True, True))
    x, y = random_particles(300, 21)
    nl = NeighborList(RADIUS, skin=skin).allocate(x, y, LO, period)
    assert_exact(nl, brute_pairs(x, y, period, RADIUS + skin))  # built with radius + skin
    builds = nl.n_builds
    assert not nl.needs_update(x, y, period)

    # One particle moves just under skin / 2: still valid; just over: rebuild.
    for step, expected in [(0.199, False), (0.201, True)]:
        x2 = x.copy()
        y2 = y.copy()
        x2[5] += step * 0.6
        y2[5] += step * 0.8
        assert nl.needs_update(x2, y2, period) is expected
    # update() without need does nothing.
    assert not nl.update(x, y, LO, period)
    assert nl.n_builds == builds

    # A move across a periodic edge is measured by the minimum image, not the jump.
    x3 = x.copy()
    hi = LO[0] + SIZE[0]
    x3[7] = hi - 0.05
    nl.update(x3, y, LO, period, force=True)
    x4 = x3.copy()
    x4[7] = LO[0] + 0.05  # moved 0.1 through the edge, wrapped
    assert not nl.needs_update(x4, y, period)

    # Without a skin every call needs an update.
    nl0 = NeighborList(RADIUS).allocate(x, y, LO, period)
    assert nl0.needs_update(x, y, period)


def test_skin_list_holds_every_current_pair():
    """The point of the skin: after moves below skin / 2, no pair within radius is missing."""
    skin = 0.3
    period = period_of((True, False))
    x, y = random_particles(500, 22)
    nl = NeighborList(RADIUS, skin=skin).allocate(x, y, LO, period)
    rng = np.random.default_rng(23)
    ang = rng.uniform(0, 2 * np.pi, x.size)
    step = 0.499 * skin
    x2 = x + step * np.cos(ang)
    y2 = y + step * np.sin(ang)
    x2 = LO[0] + np.mod(x2 - LO[0], SIZE[0])
    assert not nl.needs_update(x2, y2, period)
    current = brute_pairs(x2, y2, period, RADIUS)
    assert current <= nl.pairs()
    # And the guarantee is tight enough to matter: without the skin pairs would be missing.
    assert not current <= brute_pairs(x, y, period, RADIUS)


# ---------------------------------------------------------------------------------------------
# Refined rows: the circle's table cut to the current ellipses (what a run's passes loop over)


def refined_pairs(nl) -> set[tuple[int, int]]:
    table, counts, first = nl.rows
    return {(i, int(j)) for i in range(counts.size) for j in table[i, : counts[i]]}


@pytest.mark.parametrize("periodic", PERIODICITY, ids=PERIODIC_IDS)
def test_refined_rows_are_the_widened_union_of_ellipses(periodic):
    a, b, qmax, skin = 1.6, 0.6, 2.0, 0.3
    size = (4.5 * qmax * a, 3.3 * qmax * a)
    x, y = random_particles(600, 31, size=size)
    theta = np.random.default_rng(32).uniform(-np.pi, np.pi, x.size)
    g = tensor_arrays(theta, a, b)
    period = period_of(periodic, size)
    nl = NeighborList(qmax * a, skin=skin, n_first=400).allocate(x, y, LO, period)
    circle = nl.pairs()
    nl.refine(*g, qmax, b)
    # exactly the circle's pairs inside either ellipse widened in q by skin / b, each once, in
    # the circle's order, the first 400 particles still first
    ref = brute_elliptic(x, y, period, g, qmax + skin / b) & circle
    assert refined_pairs(nl) == ref and int(nl.rows.counts.sum()) == len(ref)
    table, counts, first = nl.rows
    for i in range(x.size):
        row = table[i, : counts[i]]
        assert (row[: first[i]] < 400).all() and (row[first[i]:] >= 400).all()
        full = nl.table[i, : nl.counts[i]]
        assert list(row) == [j for j in full if j in set(row.tolist())]
    # not vacuous: the circle holds far more; the round neighbourhood stays available
    assert len(ref) < 0.7 * len(circle) and nl.pairs() == circle
    # a rebuild refines again, with the arrays as they are then
    theta[:] = 0.0
    g2 = tensor_arrays(theta, a, b)
    for k in range(4):
        g[k][:] = g2[k]
    nl.update(x, y, LO, period, force=True)
    assert refined_pairs(nl) == brute_elliptic(x, y, period, g, qmax + skin / b) & circle


def test_refined_rows_hold_every_pair_within_a_support_while_valid():
    """The widening's point: after moves below skin / 2 (the list still valid), every pair
    inside either ellipse at the new positions is in the refined rows, and a narrower
    widening (none) would lose some."""
    a, b, qmax, skin = 1.6, 0.6, 2.0, 0.3
    size = (4.5 * qmax * a, 3.3 * qmax * a)
    period = period_of((True, True), size)
    x, y = random_particles(700, 33, size=size)
    rng = np.random.default_rng(34)
    g = tensor_arrays(rng.uniform(-np.pi, np.pi, x.size), a, b)
    nl = NeighborList(qmax * a, skin=skin).allocate(x, y, LO, period)
    nl.refine(*g, qmax, b)
    ang = rng.uniform(0, 2 * np.pi, x.size)
    x2 = LO[0] + np.mod(x + 0.499 * skin * np.cos(ang) - LO[0], size[0])
    y2 = LO[1] + np.mod(y + 0.499 * skin * np.sin(ang) - LO[1], size[1])
    assert not nl.needs_update(x2, y2, period)
    now = brute_elliptic(x2, y2, period, g, qmax)
    assert now <= refined_pairs(nl)
    assert not now <= brute_elliptic(x, y, period, g, qmax)
