"""PROTOTYPE, not part of sphlab's engine: would list-free cell passes beat the neighbour table?

Issue 6's first target (neighbour search + summation density at 0.8 of the tuned C reference)
is what a list-free pass does: sort into cells, then sum over each cell's 3x3 stencil. A scheme
step runs about ten passes per neighbour search, though. This measures, on `sphlab bench`'s
workload (square lattice, spacing 1, jitter +-0.05, m = 1, open domain, M4, h/dx = 1) with the
Rayleigh scheme's cutoff (2h + a 0.1 h skin), one density pass and one correction pass (the
symmetric pressure-gradient sum of Eq. 4) two ways:

* the engine's: `NeighborList.update` (counting sort + table fill) once, then the engine's
  `density_pass` and `pressure_pass` over the table;
* list-free: a counting sort into cells of side 2.1 h with positions, masses and pressure
  terms gathered in cell order, then each pass sums over the stencil's contiguous runs of
  sorted particles (a branch-free M4, `fastmath={"reassoc"}`).

Both give the same densities and forces to round-off (printed). Run:

    .venv/bin/python benchmarks/prototype_cell_passes.py [--sizes 100000,1000000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numba as nb
import numpy as np

from prototype_sorted import sort_by_cell  # the counting sort of prototype A (same folder)

from sphlab import bench
from sphlab.kernels.m4 import m4_dshape, m4_shape
from sphlab.neighbors import NeighborList
from sphlab.schemes import passes as engine

SIGMA = 10.0 / (7.0 * np.pi)


@nb.njit(cache=True, fastmath={"reassoc"})
def density_cells(xs, ys, ms, start, ncx, ncy, h, rho):
    inv_h = 1.0 / h
    norm = SIGMA * inv_h * inv_h
    for cy in range(ncy):
        for cx in range(ncx):
            c = cy * ncx + cx
            lo, hi = max(cx - 1, 0), min(cx + 1, ncx - 1)
            for a in range(start[c], start[c + 1]):
                s = 0.0
                for ry in range(max(cy - 1, 0), min(cy + 1, ncy - 1) + 1):
                    for b in range(start[ry * ncx + lo], start[ry * ncx + hi + 1]):
                        dx, dy = xs[a] - xs[b], ys[a] - ys[b]
                        s += ms[b] * m4_shape(np.sqrt(dx * dx + dy * dy) * inv_h)
                rho[a] = norm * s


@nb.njit(cache=True, fastmath={"reassoc"})
def pressure_cells(xs, ys, ms, pts, start, ncx, ncy, h, c_, outx, outy):
    inv_h = 1.0 / h
    norm = SIGMA * inv_h * inv_h * inv_h
    for cy in range(ncy):
        for cx in range(ncx):
            c = cy * ncx + cx
            lo, hi = max(cx - 1, 0), min(cx + 1, ncx - 1)
            for a in range(start[c], start[c + 1]):
                sx = sy = 0.0
                for ry in range(max(cy - 1, 0), min(cy + 1, ncy - 1) + 1):
                    for b in range(start[ry * ncx + lo], start[ry * ncx + hi + 1]):
                        dx, dy = xs[a] - xs[b], ys[a] - ys[b]
                        r = np.sqrt(dx * dx + dy * dy)
                        rs = r if r > 0.0 else 1.0
                        d = norm * m4_dshape(r * inv_h) / rs
                        f = ms[b] * (pts[a] + pts[b]) * (d if r > 0.0 else 0.0)
                        sx += f * dx
                        sy += f * dy
                outx[a] = -c_ * sx
                outy[a] = -c_ * sy


def median_ms(fn, reps):
    fn()
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return 1e3 * statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="100000,1000000")
    args = ap.parse_args()
    nb.set_num_threads(1)
    cref, _ = bench.CReference.build()
    print("| N | table build | table density | table correction | cell sort + gather "
          "| cell density | cell correction | C density (ref.) | max rel. diff |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in (int(s) for s in args.sizes.split(",")):
        x, y, m = bench.lattice(n)
        n, h, cut = x.size, 1.0, 2.1
        reps = 11 if n <= 200_000 else 3
        zero2, z = np.zeros(2), np.zeros(n)
        nl = NeighborList(2 * h, 0.1 * h).allocate(x, y, zero2, zero2)
        g = (np.full(n, 1 / h), z, z, np.full(n, 1 / h))
        sdet = np.full(n, SIGMA / h ** 2)
        pt = np.random.default_rng(0).normal(0.0, 1e-3, n)
        rho, ox, oy = np.empty(n), np.zeros(n), np.zeros(n)
        perm, start, ncx, ncy, xs, ys, ms = sort_by_cell(x, y, m, cut)
        pts = pt[perm]
        rs, sx, sy = np.empty(n), np.zeros(n), np.zeros(n)

        def sort_gather():
            return pt[sort_by_cell(x, y, m, cut)[0]]

        row = [
            median_ms(lambda: nl.update(x, y, zero2, zero2, force=True), reps),
            median_ms(lambda: engine.density_pass(m4_shape(0.0), True, x, y, m, sdet, *g,
                                                  nl.table, nl.counts, zero2, n, rho), reps),
            median_ms(lambda: engine.pressure_pass(True, x, y, m, pt, z, z, sdet, *g,
                                                   nl.table, nl.counts, nl.first, zero2, n, 1.0, False,
                                                   ox, oy),
                      reps),
            median_ms(sort_gather, reps),
            median_ms(lambda: density_cells(xs, ys, ms, start, ncx, ncy, h, rs), reps),
            median_ms(lambda: pressure_cells(xs, ys, ms, pts, start, ncx, ncy, h, 1.0, sx, sy),
                      reps),
            1e3 * statistics.median(cref.run(x, y, m, h, 1)["density_s"] for _ in range(reps)),
        ]
        diff = max(np.max(np.abs(rs - rho[perm]) / rho[perm]),
                   np.max(np.abs(sx - ox[perm])) / np.max(np.abs(ox)))
        print(f"| {n} | " + " | ".join(f"{v:.2f} ms" for v in row) + f" | {diff:.1e} |")


if __name__ == "__main__":
    main()
