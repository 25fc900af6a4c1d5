"""What a smaller neighbour-list skin buys the Rayleigh step (a config change, no engine change).

The bottom plate moves U dt = 0.25 h per step, more than half the default skin (0.3 h), so the
list is rebuilt once every step whatever the skin; the skin then only pads the list. On a
square lattice at h/dx = 1 the default cutoff 2.3 h takes in the ring at sqrt(5) = 2.24, about
doubling the pairs every pass walks while adding none inside the support (2h).

Run:  /work/main/.venv/bin/python benchmarks/skin_whatif.py [--n 100000] [--skins 0.3,0.1]
"""

from __future__ import annotations

import argparse
import statistics

import numba

from sphlab.bench import _timed, rayleigh_state


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="fluid particles (about)")
    ap.add_argument("--skins", default="0.3,0.1", help="skins to compare, in h")
    ap.add_argument("--reps", type=int, default=7)
    args = ap.parse_args()
    numba.set_num_threads(1)
    runs = {}
    for skin in (float(s) for s in args.skins.split(",")):
        scheme, st = rayleigh_state(args.n, [f"scheme.skin={skin}"])
        for _ in range(3):  # compile; the plate starts
            scheme.step(st)
        runs[skin] = (scheme, st, st.stats["rebuilds"], [])
    for _ in range(args.reps):  # interleaved: every skin sees the same load
        for scheme, st, _, times in runs.values():
            times.append(_timed(lambda: scheme.step(st)))
    print("| skin / h | N | step s (median) | rebuilds / step | list pairs / particle |\n"
          "|---|---|---|---|---|")
    for skin, (scheme, st, r0, times) in runs.items():
        print(f"| {skin} | {st.nf} | {statistics.median(times):.4f} | "
              f"{(st.stats['rebuilds'] - r0) / args.reps:.2f} | {st.nl.counts.mean():.1f} |")


if __name__ == "__main__":
    main()
