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

# v<op>pd on a ymm (AVX2) or zmm (AVX-512) register: four or eight doubles at once
PACKED = re.compile(r"\bv\w+pd\s[^\n]*%[yz]mm")
CHILD = "from sphlab.vector_check import _child; _child()"


def packed_count(asm: str) -> int:
    """The packed 256/512-bit double-precision instructions in x86 assembly text."""
    return len(PACKED.findall(asm))


def wide_vectors() -> bool:
    """Whether this is an x86-64 machine with AVX2 or AVX-512 (where the count means
    something); other machines' assembly is not read here."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    try:
        with open("/proc/cpuinfo") as f:
            flags = f.read()
    except OSError:
        return False
    return " avx2" in flags or " avx512f" in flags


def density_loop_packed(timeout: float = 600.0) -> int | None:
    """Packed instructions in the freshly compiled density loop, or None if the child failed."""
    with tempfile.TemporaryDirectory(prefix="sphlab-asm-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        try:
            done = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                                  env=env, timeout=timeout, cwd=cache)
        except (OSError, subprocess.TimeoutExpired):
            return None
    lines = done.stdout.split()
    return int(lines[-1]) if done.returncode == 0 and lines and lines[-1].isdigit() else None


def check() -> tuple[int | None, str]:
    """(the count, '' or a note for the bench's output)."""
    if not wide_vectors():
        return None, ""
    n = density_loop_packed()
    if n is None:
        return None, "whether sphlab's pair loops are vectorised is unchecked (the child failed)"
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
    asm = "".join(passes.density_range.inspect_asm().values())
    print(packed_count(asm))
