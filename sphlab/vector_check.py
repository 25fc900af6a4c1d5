"""Whether the engine's pair loops compile to packed SIMD arithmetic on this machine.

A run-time flag inside a pair loop once kept every loop scalar for several releases while the
figures only said "slower than C" (docs/performance.md). This compiles the summation-density
loop afresh, with the M4 kernel bound as a run binds it, in a child process whose numba cache
is an empty temporary folder (numba shows no assembly for a loop loaded from its cache), and
counts the packed double-precision instructions on 256- or 512-bit registers in it.
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
import sys
import tempfile
import warnings

# v<op>pd on a ymm (AVX2) or zmm (AVX-512) register: four or eight doubles at once
PACKED = re.compile(r"\bv\w+pd\s[^\n]*%[yz]mm")
CHILD = "from sphlab.vector_check import _child; _child()"


def packed_count(asm: str) -> int:
    """The packed 256/512-bit double-precision instructions in x86 assembly text."""
    return len(PACKED.findall(asm))


def wide_vectors() -> bool:
    """Whether numba compiles for an x86-64 target with AVX2 or AVX-512 here (the host's CPU, or
    NUMBA_CPU_NAME / NUMBA_CPU_FEATURES if set): where the count means something."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    import llvmlite.binding as llvm
    from numba.core import config

    if config.CPU_NAME == "generic" and not config.CPU_FEATURES:
        return False
    features = config.CPU_FEATURES or llvm.get_host_cpu_features().flatten()
    return "+avx2" in features or "+avx512f" in features


def density_loop_packed(timeout: float = 600.0) -> tuple[int | None, str]:
    """(packed instructions in the freshly compiled density loop, '') or (None, why not)."""
    try:
        with tempfile.TemporaryDirectory(prefix="sphlab-asm-") as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            done = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                                  env=env, timeout=timeout, cwd=cache)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return None, f"{type(exc).__name__}: {exc}"
    words = done.stdout.split()
    if done.returncode == 0 and words and words[-1].isdigit():
        return int(words[-1]), ""
    last = (done.stderr.strip().splitlines() or ["no output"])[-1]
    return None, f"exit {done.returncode}: {last}"


def check() -> tuple[int | None, str]:
    """(the count, '') on an AVX2 / AVX-512 target, else (None, '' or a note for the bench)."""
    if not wide_vectors():
        return None, ""
    n, why = density_loop_packed()
    if n is None:
        return None, f"whether sphlab's pair loops are vectorised is unchecked ({why})"
    if n == 0:
        return 0, ("sphlab's density loop holds no packed arithmetic on this machine: its pair "
                   "loops run scalar (a run-time branch in an inner loop is the usual cause)")
    return n, ""


def _child() -> None:
    import numpy as np

    from .loop_inputs import Kern
    from .neighbors import NeighborList
    from .registry import registries
    from .specialize import engine_passes

    regs = registries()
    kernel = regs["kernel"].get("m4")()
    passes = engine_passes(kernel, regs["wall_model"].get("normal_only")(),
                           regs["viscosity"].get("none")())
    g = np.arange(6.0)
    x, y = np.repeat(g, 6), np.tile(g, 6)
    n, zero = x.size, np.zeros(2)
    nl = NeighborList(kernel.support).allocate(x, y, zero, zero)
    kern = Kern.of(True, np.full(n, kernel.sigma), np.ones(n), np.zeros(n), np.zeros(n),
                   np.ones(n))
    passes.density_pass(kernel.shape(0.0), kern, nl.rows, x, y, zero, np.ones(n), n, np.empty(n))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numba warns, and shows nothing, for cached code
        asm = "".join(passes.density_range.inspect_asm().values())
    if "parfor_gufunc" not in asm:
        sys.exit("no parallel loop body in the density loop's assembly")
    print(packed_count(asm))
