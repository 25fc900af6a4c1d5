"""PROTOTYPE, not part of sphlab's engine: how fast a cell-sorted summation density can be in
numba, to size the engine changes that docs/performance.md proposes for issue 6.

Nothing in sphlab imports this file. It measures, on `sphlab bench`'s workload (square lattice,
spacing 1, jitter +-0.05, m = 1, open domain, M4, self term included) and against the same
C reference (sphlab/data/density_ref.c), three ways of doing what sphlab.neighbors +
sphlab.schemes.passes.density_pass do today:

A. "sorted, no list": the C reference's algorithm in numba -- counting sort of the particles
   into cells of side 2h (rows along x), positions and masses gathered in cell order, the
   3x3 stencil's three contiguous runs gathered into one buffer per cell, a branchless M4
   (w = max(2-q,0)^3/4 - max(1-q,0)^3) over every candidate, and fastmath so that LLVM may
   vectorise the sum (deterministic for a given build, but not the sequential sum's bits).
B. "sorted table": the same sort, then a dense (N, cap) neighbour table in *sorted* indices
   filled from the contiguous runs (what a multi-pass scheme needs: the table is reused by
   the density, correction and viscosity passes), and a branchless density pass over it.
C. "today": sphlab.neighbors.NeighborList.update + the engine's density_pass, for reference.
E. today's loop and today's table (no sort) with only the kernel made branchless, then also
   fastmath's reassociation (NaN-safe flags: reassoc, contract, nsz, arcp), at skin 0 and
   the scheme's 0.3 h: which of the changes buys what.
D. a corrector iteration (Eq. 1 density + Eq. 4 correction, fluid only, open domain) over the
   sorted table of B, branchless, against the engine's density_pass + pressure_pass on the
   same particles, in C density passes per particle (issue 6's "at most 2.5").

Run:  /work/main/.venv/bin/python benchmarks/prototype_sorted.py [--sizes 10000,100000]
"""

from __future__ import annotations

import argparse
import math
import statistics

import numba as nb
import numpy as np

from sphlab import bench

SIGMA = 10.0 / (7.0 * math.pi)


@nb.njit(cache=True)
def sort_by_cell(x, y, m, width):
    """Counting sort into square cells of side `width`, numbered row by row along x."""
    n = x.size
    x0, y0 = x.min(), y.min()
    ncx = int((x.max() - x0) / width) + 1
    ncy = int((y.max() - y0) / width) + 1
    cell = np.empty(n, np.int64)
    start = np.zeros(ncx * ncy + 1, np.int64)
    for i in range(n):
        c = int((y[i] - y0) / width) * ncx + int((x[i] - x0) / width)
        cell[i] = c
        start[c + 1] += 1
    for c in range(ncx * ncy):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    perm = np.empty(n, np.int64)
    for i in range(n):
        perm[fill[cell[i]]] = i
        fill[cell[i]] += 1
    xs, ys, ms = np.empty(n), np.empty(n), np.empty(n)
    for s in range(n):
        xs[s], ys[s], ms[s] = x[perm[s]], y[perm[s]], m[perm[s]]
    return perm, start, ncx, ncy, xs, ys, ms


@nb.njit(cache=True, fastmath=True)
def density_cells(xs, ys, ms, start, ncx, ncy, h, rho_s):
    """A: every candidate of the 3x3 stencil, branchless kernel, no neighbour list."""
    inv_h = 1.0 / h
    norm = SIGMA * inv_h * inv_h
    most = 0
    for c in range(ncx * ncy):
        most = max(most, start[c + 1] - start[c])
    bx, by, bm = np.empty(9 * most + 1), np.empty(9 * most + 1), np.empty(9 * most + 1)
    for cy in range(ncy):
        for cx in range(ncx):
            c = cy * ncx + cx
            if start[c] == start[c + 1]:
                continue
            lo, hi = max(cx - 1, 0), min(cx + 1, ncx - 1)
            k = 0
            for ry in range(max(cy - 1, 0), min(cy + 1, ncy - 1) + 1):
                for b in range(start[ry * ncx + lo], start[ry * ncx + hi + 1]):
                    bx[k], by[k], bm[k] = xs[b], ys[b], ms[b]
                    k += 1
            for a in range(start[c], start[c + 1]):
                s = 0.0
                for b in range(k):
                    dx, dy = xs[a] - bx[b], ys[a] - by[b]
                    q = math.sqrt(dx * dx + dy * dy) * inv_h
                    t2, t1 = max(2.0 - q, 0.0), max(1.0 - q, 0.0)
                    s += bm[b] * (0.25 * t2 * t2 * t2 - t1 * t1 * t1)
                rho_s[a] = norm * s


@nb.njit(cache=True)
def fill_sorted(xs, ys, start, ncx, ncy, radius, table, counts):
    """B: a neighbour table in sorted indices (self excluded), from the contiguous runs."""
    r2 = radius * radius
    longest = 0
    for cy in range(ncy):
        for cx in range(ncx):
            c = cy * ncx + cx
            lo, hi = max(cx - 1, 0), min(cx + 1, ncx - 1)
            for a in range(start[c], start[c + 1]):
                k = 0
                for ry in range(max(cy - 1, 0), min(cy + 1, ncy - 1) + 1):
                    for b in range(start[ry * ncx + lo], start[ry * ncx + hi + 1]):
                        dx, dy = xs[a] - xs[b], ys[a] - ys[b]
                        inside = (dx * dx + dy * dy < r2) and b != a
                        if k < table.shape[1]:
                            table[a, k] = b  # written always, kept only if inside: no branch
                        k += inside
                counts[a] = min(k, table.shape[1])
                longest = max(longest, k)
    return longest


@nb.njit(cache=True, fastmath=True)
def density_table(xs, ys, ms, table, counts, h, rho_s):
    """B: the density pass over the sorted table, branchless kernel, self term added."""
    inv_h = 1.0 / h
    norm = SIGMA * inv_h * inv_h
    for a in range(xs.size):
        s = ms[a]  # w(0) = 1
        for k in range(counts[a]):
            b = table[a, k]
            dx, dy = xs[a] - xs[b], ys[a] - ys[b]
            q = math.sqrt(dx * dx + dy * dy) * inv_h
            t2, t1 = max(2.0 - q, 0.0), max(1.0 - q, 0.0)
            s += ms[b] * (0.25 * t2 * t2 * t2 - t1 * t1 * t1)
        rho_s[a] = norm * s


@nb.njit(cache=True, fastmath=True)
def correction_table(xs, ys, ms, rho, table, counts, h, rho0, c, dvx, dvy):
    """D: dv_a = -C sum_b m_b (p_a + p_b) grad_a W_ab, p = (rho - rho0) / rho^2 (Eq. 4), with
    M4's w'(q) = 3 max(1-q,0)^2 - 3/4 max(2-q,0)^2 written without branches."""
    inv_h = 1.0 / h
    norm = SIGMA * inv_h * inv_h * inv_h * inv_h  # sigma / h^2 from W, 1 / h^2 from grad q
    for a in range(xs.size):
        pa = (rho[a] - rho0) / (rho[a] * rho[a])
        sx, sy = 0.0, 0.0
        for k in range(counts[a]):
            b = table[a, k]
            dx, dy = xs[a] - xs[b], ys[a] - ys[b]
            q = max(math.sqrt(dx * dx + dy * dy) * inv_h, 1e-300)
            t2, t1 = max(2.0 - q, 0.0), max(1.0 - q, 0.0)
            pb = (rho[b] - rho0) / (rho[b] * rho[b])
            f = ms[b] * (pa + pb) * norm * (3.0 * t1 * t1 - 0.75 * t2 * t2) / q
            sx += f * dx
            sy += f * dy
        dvx[a] = -c * sx
        dvy[a] = -c * sy


@nb.njit(cache=True, inline="always")
def m4_branchless(q):
    t2, t1 = max(2.0 - q, 0.0), max(1.0 - q, 0.0)
    return 0.25 * t2 * t2 * t2 - t1 * t1 * t1


def _today_loop(shape, fastmath):
    """E: the engine's density_pass loop for an isotropic kernel, with a given shape."""
    from sphlab.space import min_image

    @nb.njit(fastmath=fastmath)
    def density(x, y, m, sdet, g, table, counts, period, rho):
        for a in range(x.size):
            s = m[a] * sdet[a] * shape(0.0)
            for k in range(counts[a]):
                b = table[a, k]
                u = g[a] * min_image(x[a] - x[b], period[0])
                v = g[a] * min_image(y[a] - y[b], period[1])
                s += m[b] * sdet[a] * shape(math.sqrt(u * u + v * v))
            rho[a] = s
    return density


def separate(x, y, m, h, reps, cref):
    """E: C density passes / (today's loop with each change), over today's NeighborList."""
    from sphlab.kernels.m4 import m4_shape
    from sphlab.neighbors import NeighborList

    safe = {"reassoc", "contract", "nsz", "arcp"}
    loops = {"branchy (today)": _today_loop(m4_shape, False),
             "branchless": _today_loop(m4_branchless, False),
             "branchless + reassoc": _today_loop(m4_branchless, safe)}
    n, zero, rho = x.size, np.zeros(2), np.empty(x.size)
    g, sdet = np.full(n, 1.0 / h), np.full(n, SIGMA / (h * h))
    rows = []
    for skin in (0.0, 0.3):
        nl = NeighborList(2 * h, skin * h).allocate(x, y, zero, zero)
        args = (x, y, m, sdet, g, nl.table, nl.counts, zero, rho)
        times = {k: [] for k in ("C", *loops)}
        for f in loops.values():
            f(*args)
        for _ in range(reps):
            times["C"].append(cref.run(x, y, m, h, 1)["density_s"])
            for k, f in loops.items():
                times[k].append(bench._timed(lambda: f(*args)))
        c = statistics.median(times["C"])
        rows.append((skin, nl.counts.mean() + 1,
                     {k: c / statistics.median(times[k]) for k in loops}))
    return rows


@nb.njit(cache=True)
def unsort(perm, rho_s, rho):
    for s in range(perm.size):
        rho[perm[s]] = rho_s[s]


def prototype(x, y, m, h, reps, cref):
    """Median seconds of C, A and B, search + density and density only; rho of A and B."""
    n = x.size
    rho_a, rho_b, rho_s = np.empty(n), np.empty(n), np.empty(n)
    sorted_ = sort_by_cell(x, y, m, 2 * h)
    perm, start, ncx, ncy, xs, ys, ms = sorted_
    table, counts = np.zeros((n, int(12 * (h + 0.5) ** 2)), np.int32), np.zeros(n, np.int32)

    def a_search():
        p, st, cx, cy, xs_, ys_, ms_ = sort_by_cell(x, y, m, 2 * h)
        density_cells(xs_, ys_, ms_, st, cx, cy, h, rho_s)
        unsort(p, rho_s, rho_a)

    def b_search():
        p, st, cx, cy, xs_, ys_, ms_ = sort_by_cell(x, y, m, 2 * h)
        assert fill_sorted(xs_, ys_, st, cx, cy, 2 * h, table, counts) <= table.shape[1]
        density_table(xs_, ys_, ms_, table, counts, h, rho_s)
        unsort(p, rho_s, rho_b)

    runs = {"A": (a_search, lambda: density_cells(xs, ys, ms, start, ncx, ncy, h, rho_s)),
            "B": (b_search, lambda: density_table(xs, ys, ms, table, counts, h, rho_s))}
    times = {k: ([], []) for k in ("C", *runs)}
    for search, dens in runs.values():
        search()
    for _ in range(reps):  # interleaved with the C reference: the same load for all
        c = cref.run(x, y, m, h, 1)
        times["C"][0].append(c["search_density_s"])
        times["C"][1].append(c["density_s"])
        for name, (search, dens) in runs.items():
            times[name][0].append(bench._timed(search))
            times[name][1].append(bench._timed(dens))
    med = statistics.median
    return {k: (med(a), med(b)) for k, (a, b) in times.items()}, rho_a, rho_b


def corrector(x, y, m, h, reps, engine, cref, skin=0.0):
    """D: seconds of one corrector iteration, prototype (sorted table) and the engine's passes,
    both over lists of cutoff (2 + skin) h (the scheme's default skin is 0.3 h)."""
    from sphlab.loop_inputs import Kern, Props
    from sphlab.neighbors import NeighborList
    from sphlab.registry import registries
    from sphlab.specialize import engine_passes

    n, c, h_ = x.size, 1.6, h
    rho0 = 1.0 * 0.999  # a target a little below the lattice density, so that p != 0
    cut = (2.0 + skin) * h
    perm, start, ncx, ncy, xs, ys, ms = sort_by_cell(x, y, m, cut)
    table, counts = np.zeros((n, int(4 * cut * cut) + 4), np.int32), np.zeros(n, np.int32)
    assert fill_sorted(xs, ys, start, ncx, ncy, cut, table, counts) <= table.shape[1]
    rho_s, dvx_s, dvy_s = np.empty(n), np.empty(n), np.empty(n)

    def proto():
        density_table(xs, ys, ms, table, counts, h_, rho_s)
        correction_table(xs, ys, ms, rho_s, table, counts, h_, rho0, c, dvx_s, dvy_s)

    regs = registries()
    kernel, _ = engine
    passes = engine_passes(kernel, regs["wall_model"].get("normal_only")(),
                           regs["viscosity"].get("none")())
    origin, period = np.zeros(2), np.zeros(2)
    nl = NeighborList(2 * h, skin * h).allocate(x, y, origin, period)
    g = (np.full(n, 1 / h), np.zeros(n), np.zeros(n), np.full(n, 1 / h))
    sdet, rho, pt = np.full(n, kernel.sigma / h**2), np.empty(n), np.empty(n)
    zeros = np.zeros(n)
    dvx, dvy = np.empty(n), np.empty(n)

    kern = Kern.of(True, sdet, *g)
    props = Props(m, zeros, zeros, np.zeros(n, np.int8), np.zeros(n, np.int8), zeros)
    w0 = kernel.shape(0.0)

    def today():
        passes.density_pass(w0, kern, nl.rows, x, y, period, m, n, rho)
        passes.homogenisation_pressure(rho, rho0, pt, n)
        passes.pressure_pass(kern, nl.rows, x, y, period, props, pt, n, c, False, (), dvx, dvy)

    proto(), today()
    diff = np.max(np.abs(dvx_s - dvx[perm]) + np.abs(dvy_s - dvy[perm])) / np.max(np.abs(dvx))
    t_c, t_proto, t_today = [], [], []
    for _ in range(reps):  # interleaved, so that all three see the same load
        t_c.append(cref.run(x, y, m, h, 1)["density_s"])
        t_proto.append(bench._timed(proto))
        t_today.append(bench._timed(today))
    med = statistics.median
    return med(t_c), med(t_proto), med(t_today), diff


def main():
    ap = argparse.ArgumentParser(description="prototype cell-sorted density passes (not sphlab)")
    ap.add_argument("--sizes", default="10000,100000,1000000")
    args = ap.parse_args()
    nb.set_num_threads(1)
    cref, why = bench.CReference.build()
    if cref is None:
        raise SystemExit(f"needs the C reference: {why}")
    engine, corr, sep = bench.density_engine(), [], []
    print("| N | h/dx | what | search + density pairs/s | ratio to C | density only pairs/s "
          "| ratio to C | max rel. diff to C |\n|---|---|---|---|---|---|---|---|")
    for n in (int(s) for s in args.sizes.split(",")):
        x, y, m = bench.lattice(n)
        reps = bench._repeats(n, False)
        for h in (1.0, 1.3):
            today, c = bench.sphlab_density(x, y, m, h, reps, engine, cref)
            proto, rho_a, rho_b = prototype(x, y, m, h, reps, cref)
            rows = [("sphlab today", today["search_density_s"], today["density_s"],
                     today["rho"], c["search_density_s"], c["density_s"]),
                    ("prototype A, sorted, no list", *proto["A"], rho_a, *proto["C"]),
                    ("prototype B, sorted table", *proto["B"], rho_b, *proto["C"])]
            print(f"| {x.size} | {h} | C reference | {c['pairs'] / c['search_density_s']:.3e} "
                  f"| 1 | {c['pairs'] / c['density_s']:.3e} | 1 | 0 |")
            for what, ts, td, rho, cs, cd in rows:  # each against the C run beside it
                diff = np.max(np.abs(rho - c["rho"]) / c["rho"])
                print(f"| {x.size} | {h} | {what} | {c['pairs'] / ts:.3e} | {cs / ts:.2f} | "
                      f"{c['pairs'] / td:.3e} | {cd / td:.2f} | {diff:.1e} |", flush=True)
            for skin in (0.0, 0.3):
                corr.append((x.size, h, skin, *corrector(x, y, m, h, reps, engine, cref, skin)))
            sep.append((x.size, h, separate(x, y, m, h, reps, cref)))
    print("\n| N | h/dx | skin/h | corrector iteration | C density passes | max rel. diff |\n"
          "|---|---|---|---|---|---|")
    for n, h, skin, c_s, t_proto, t_today, diff in corr:
        print(f"| {n} | {h} | {skin} | prototype D, sorted table | {t_proto / c_s:.2f} | "
              f"{diff:.1e} |")
        print(f"| {n} | {h} | {skin} | sphlab today (density_pass + pressure_pass) | "
              f"{t_today / c_s:.2f} | |")
    print("\n| N | h/dx | skin/h | list pairs/particle | density only, x C: branchy (today) | "
          "branchless | branchless + reassoc |\n|---|---|---|---|---|---|---|")
    for n, h, rows in sep:
        for skin, pairs, r in rows:
            ratios = " | ".join(f"{v:.2f}" for v in r.values())
            print(f"| {n} | {h} | {skin} | {pairs:.1f} | {ratios} |")


if __name__ == "__main__":
    main()
