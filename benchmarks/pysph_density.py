"""PySPH's summation density on `sphlab bench`'s workload, for the side-by-side in
docs/performance.md. Run it with PySPH's own interpreter, not sphlab's (PySPH is not a
dependency of sphlab):

    python3 -m venv /tmp/pysph-venv
    /tmp/pysph-venv/bin/pip install pysph scipy       # PySPH 1.0b2; builds its Cython code
    OMP_NUM_THREADS=1 /tmp/pysph-venv/bin/python benchmarks/pysph_density.py --save /tmp/pysph

Workload (the same as sphlab.bench.lattice): a square lattice of spacing 1 jittered by
+-0.05 with numpy's default_rng(0), m = 1, open domain, PySPH's CubicSpline (the M4 spline,
sigma = 10 / (7 pi h^2), support 2h), SummationDensity (self term included), through
SPHEvaluator with its default LinkedListNNPS (cached neighbours). "neighbour search +
density" is SPHEvaluator.update() + evaluate(); "density only" is evaluate() with the cached
neighbours. pairs/s counts ordered pairs within 2h, self pairs included, as sphlab bench does.
``--save DIR`` writes each case's rho as DIR/rho_<n>_<h>.npy, to compare with sphlab's
density on the same particles (docs/performance.md shows the one-line check). With a C
compiler on PATH, each repeat also runs sphlab/data/density_ref.c (compiled as `sphlab bench`
compiles it), so that the ratio to C is taken under the same load as sphlab's.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from sphlab.bench import C_SOURCE as C_REFERENCE  # sphlab/data/density_ref.c


def lattice(n, seed=0, jitter=0.05):
    """sphlab.bench.lattice, repeated here so that this script needs no sphlab."""
    side = max(int(round(np.sqrt(n))), 2)
    i, j = np.meshgrid(np.arange(side, dtype=float), np.arange(side, dtype=float), indexing="ij")
    rng = np.random.default_rng(seed)
    x = i.ravel() + rng.uniform(-jitter, jitter, side * side)
    y = j.ravel() + rng.uniform(-jitter, jitter, side * side)
    return x, y, np.ones(side * side)


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def c_reference(tmp):
    """sphlab/data/density_ref.c as a ctypes function (x, y, m, h) -> (search s, density s)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    lib = Path(tmp) / "density_ref.so"
    subprocess.run([cc, "-O3", "-march=native", "-fno-math-errno", "-fopenmp-simd", "-shared",
                    "-fPIC", "-o", str(lib), str(C_REFERENCE),
                    "-lm"], check=True)
    fn = ctypes.CDLL(str(lib)).density_ref
    dp = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [ctypes.c_int64, dp, dp, dp, ctypes.c_double, ctypes.c_int, dp, dp]

    def run(x, y, m, h):
        rho, out = np.empty(x.size), np.zeros(3)
        ptr = lambda a: a.ctypes.data_as(dp)  # noqa: E731
        if fn(x.size, ptr(x), ptr(y), ptr(m), h, 1, ptr(rho), ptr(out)):
            raise MemoryError("density_ref")
        return out[0], out[1]

    return run


def count_pairs(x, y, h):
    """Ordered pairs within 2h, self included (a cell sort, so 1e6 particles stay cheap)."""
    from scipy.spatial import cKDTree

    return int(cKDTree(np.c_[x, y]).query_pairs(2 * h - 1e-12, output_type="ndarray").shape[0]
               * 2 + x.size)


def case(n, h, reps, cref):
    from pysph.base.kernels import CubicSpline
    from pysph.base.utils import get_particle_array
    from pysph.sph.basic_equations import SummationDensity
    from pysph.sph.equation import Group
    from pysph.tools.sph_evaluator import SPHEvaluator

    x, y, m = lattice(n)
    pa = get_particle_array(name="fluid", x=x, y=y, m=m, h=np.full(x.size, h), rho=np.zeros(x.size))
    eqs = [Group(equations=[SummationDensity(dest="fluid", sources=["fluid"])])]
    t0 = time.perf_counter()
    ev = SPHEvaluator(arrays=[pa], equations=eqs, dim=2, kernel=CubicSpline(dim=2))
    ev.evaluate()  # first call: builds the neighbour cache
    setup = time.perf_counter() - t0

    def search_density():
        ev.update()
        ev.evaluate()

    ts, td, cs, cd = [], [], [], []
    for _ in range(reps):  # interleaved with the C reference: both see the same load
        if cref:
            c = cref(x, y, m, h)
            cs.append(c[0])
            cd.append(c[1])
        ts.append(timed(search_density))
        td.append(timed(ev.evaluate))
    med = statistics.median
    pairs = count_pairs(x, y, h)
    rec = {"n_particles": int(x.size), "h_over_dx": h, "setup_s": setup,
           "search_density_s": med(ts), "density_s": med(td), "pairs": pairs,
           "search_density_pairs_per_s": pairs / med(ts), "density_pairs_per_s": pairs / med(td)}
    if cref:
        rec.update(c_search_density_s=med(cs), c_density_s=med(cd),
                   search_density_ratio_to_c=med(cs) / med(ts),
                   density_ratio_to_c=med(cd) / med(td))
    return rec, pa.get("rho").copy()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10000,100000,1000000")
    ap.add_argument("--hs", default="1.0,1.3")
    ap.add_argument("--save", metavar="DIR", help="write rho of each case as .npy files here")
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args()
    out, tmp = [], tempfile.TemporaryDirectory(prefix="pysph-bench-")
    cref = c_reference(tmp.name)
    for n in (int(s) for s in args.sizes.split(",")):
        for h in (float(s) for s in args.hs.split(",")):
            rec, rho = case(n, h, 3 if n >= 500_000 else 7, cref)
            out.append(rec)
            print(f"PySPH N={rec['n_particles']} h/dx={h}: search+density "
                  f"{rec['search_density_pairs_per_s']:.3e} pairs/s, density only "
                  f"{rec['density_pairs_per_s']:.3e} pairs/s "
                  f"({rec['pairs'] / rec['n_particles']:.2f} pairs/particle, "
                  f"setup {rec['setup_s']:.1f} s)", flush=True)
            if cref:
                print(f"  ratio to C: search+density {rec['search_density_ratio_to_c']:.3f}, "
                      f"density only {rec['density_ratio_to_c']:.3f}", flush=True)
            if args.save:
                Path(args.save).mkdir(parents=True, exist_ok=True)
                np.save(Path(args.save) / f"rho_{n}_{h}.npy", rho)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
