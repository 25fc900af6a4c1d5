"""`sphlab bench`: sphlab's speed, every figure also as a ratio to a tuned C reference.

The cases of issues 6 and 26, medians of repeats, one thread unless a case says otherwise:

* summation density (Eq. 1, M4 kernel, self term included) on a 2-D square lattice of spacing
  1, jittered by +-0.05, m = 1, open domain, at N = 1e4, 1e5, 1e6 and h/dx = 1.0, 1.3: with a
  fresh neighbour search (``NeighborList.update`` + ``density_pass``) and with the list
  reused (density only). The C reference (sphlab/data/density_ref.c, compiled here at run time
  when a compiler is present) runs on the very same arrays, and its densities are checked
  against sphlab's (``c_ref_max_rel_diff``);
* one density-homogenisation step of the Rayleigh scene (configs/rayleigh.yaml), per
  particle-iteration (fluid particles x corrector iterations), at the config's size (760
  fluid particles), ~2000 and ~1e4, 1e5, 1e6 fluid particles (length and height scaled
  together), circular and elliptic (f = 0.6) kernels, the elliptic one twice: with the
  config's fixed axes (every particle the same G) and with *turning axes*, each kernel's
  major axis along the circle about the strip's centre through it, the field turned by
  0.001 rad every step (what a flow-following strategy costs: a different G per particle,
  two kernel evaluations per pair, the rows refined every step); and one corrector iteration alone
  (density pass + correction pass with the tentative move and the velocity update, timed as
  the scheme's N iterations in their one compiled call, over N), as C density passes per
  particle;
* one corrector iteration and one WCSPH step on the workload lattice in its periodic box (no
  walls; 1e5 and 1e6 particles, h/dx = 1.0, 1.3; the schemes' default parameters, Morris
  viscosity nu = 0.15, random velocities of std 0.1): the same iteration as the Rayleigh case
  (from zero velocities, the list kept) and consecutive ``WCSPH.step`` calls (continuity
  density with delta-SPH, Tait, kick-drift-kick), each repeat beside the same work done by
  the C references of sphlab/data/step_ref.c on the same particles (``ratio_to_c``), whose
  velocities are compared with sphlab's (``c_ref_max_rel_diff``), and beside a C density
  pass (``c_density_passes``; ``c_ref_density_passes`` for the C step's own cost);
* compile time (a fresh numba cache, in a subprocess) and warm start (cache populated): the
  time from launching the process to the end of the first time step of ``simulate``, and
  the wall time of a one-step ``sphlab run``;
* peak memory (the peak resident set of a subprocess, VmHWM) at 1e6 fluid particles, and per
  particle from the difference to the paper size.

pairs/s counts ordered pairs (a, b) with |r_ab| < 2h, the self pair included: about 11 per
particle at h/dx = 1.0 and 21 at 1.3, the convention of issue 6's reference table.
``ratio_to_c`` is sphlab's throughput over the C reference's (1 = as fast as C; the C
reference always runs on one thread). The reference is built with numba's floating-point
semantics (``C_FLAGS``; ``$CC`` may carry words of its own, ``$CFLAGS`` follow sphlab's) and
checked to be vectorised: its density pass against a scalar build of the same source on the
same particles must gain ``VECTOR_GAIN``, else the bench says so and marks every ratio to it
with ``*`` (step_ref.c is built with the same flags; its gain over its own scalar build is
recorded as ``c_ref_vector_gain``). Each case also records the 1-minute load average:
other processes on the machine make every figure slower, so read them with it.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import resource
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from . import vector_check
from .errors import UserError
from .loop_inputs import Kern

# Both inside the package (sphlab/data/), so that `sphlab bench` runs from any install.
DATA = Path(__file__).resolve().parent / "data"
C_SOURCE = DATA / "density_ref.c"
STEP_SOURCE = DATA / "step_ref.c"  # a corrector iteration and a WCSPH step (includes C_SOURCE)
RAYLEIGH = DATA / "configs" / "rayleigh.yaml"
# numba's floating-point semantics (LLVM: no FP traps, no errno, no contraction into FMA unless
# asked), so that the reference is vectorised as the compiled loops can be and computes the same
# sums: gcc, trapping math on by default, leaves the branchless kernel scalar (2-4x slower).
C_FLAGS = ["-O3", "-march=native", "-fno-math-errno", "-fno-trapping-math", "-ffp-contract=off",
           "-fopenmp-simd"]
# The same build without vectorisation, per compiler family: the self-check's baseline.
SCALAR_FLAGS = {"gcc": ["-fno-tree-vectorize", "-fno-tree-slp-vectorize"],
                "clang": ["-fno-vectorize", "-fno-slp-vectorize"]}
# The vectorised kernel against its scalar build, at least, else the reference is not tuned:
# an unvectorised build measures 0.95-1.0x, the vectorised one 1.8-2.0x (AVX2, four doubles,
# no FMA contraction; docs/performance.md), so 1.5 tells them apart where 2.0 sits on the second.
VECTOR_GAIN = 1.5
JITTER = 0.05  # the workload's lattice jitter, in units of the spacing
SEARCH = "neighbour search + density"
DENSITY = "density only"
STEP = "Rayleigh step"
CORRECTOR = "corrector iteration"
COLD, WARM = "cold start to first step", "warm start to first step"
MEMORY = "peak memory, Rayleigh step"
ELLIPTIC = ["kernel.name=elliptic", "kernel.f=0.6"]  # the paper's Rayleigh kernel
TURNING = "elliptic f=0.6 turning axes"
LATTICE_CORRECTOR = "corrector iteration, periodic lattice"
LATTICE_WCSPH = "wcsph step, periodic lattice"
NU = 0.15  # the lattice cases' Morris viscosity (the Rayleigh config's)
SPEED = 0.1  # and the std of their initial velocities (U = 1)


def _repeats(n: int, quick: bool) -> int:
    """Enough repeats for a stable median, few enough that 1e6 particles stay affordable."""
    if n >= 500_000:
        return 3
    if n >= 50_000:
        return 3 if quick else 7
    return 11 if quick else 21


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def lattice(n: int, seed: int = 0):
    """The workload: a square lattice of about n points, spacing 1, jitter +-0.05, m = 1."""
    side = max(int(round(math.sqrt(n))), 2)
    i, j = np.meshgrid(np.arange(side, dtype=float), np.arange(side, dtype=float), indexing="ij")
    rng = np.random.default_rng(seed)
    x = i.ravel() + rng.uniform(-JITTER, JITTER, side * side)
    y = j.ravel() + rng.uniform(-JITTER, JITTER, side * side)
    return x, y, np.ones(side * side)


# ---------------------------------------------------------------------------------------------
# The C reference


def _c_command() -> tuple[list[str] | None, str]:
    """(the compiler command with its own words, '') from $CC (which may carry flags, as make
    allows) or the first of cc, gcc, clang on PATH; (None, why) when there is none."""
    if os.environ.get("CC"):
        try:
            words = shlex.split(os.environ["CC"])
        except ValueError as exc:
            return None, f"CC={os.environ['CC']!r}: {exc}"
        if not words or not shutil.which(words[0]):
            return None, f"CC={os.environ['CC']!r}: {words[0] if words else 'empty'} not found"
        return words, ""
    cc = next(filter(None, map(shutil.which, ("cc", "gcc", "clang"))), None)
    return ([cc], "") if cc else (None, "no C compiler (cc, gcc or clang) on PATH")


def _family(cc: list[str]) -> str:
    try:
        out = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        out = ""
    return "clang" if "clang" in out.lower() else "gcc"


def _compile(cc: list[str], flags: list[str], where: Path, name: str, source: Path = C_SOURCE):
    """(the loaded library, the command, '') or (None, the command, why)."""
    lib_path = where / f"{name}.so"
    cmd = [*cc, *flags, "-shared", "-fPIC", "-o", str(lib_path), str(source), "-lm"]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return None, cmd, str(exc)
    if done.returncode:
        return None, cmd, (done.stderr.strip().splitlines() or ["(no message)"])[0]
    lib = ctypes.CDLL(str(lib_path))
    dp, i64, i32 = ctypes.POINTER(ctypes.c_double), ctypes.c_int64, ctypes.c_int
    signatures = {"density_ref": [i64, dp, dp, dp, ctypes.c_double, i32, dp, dp],
                  "corrector_ref": [i64, dp, dp, dp, dp, dp, dp, dp, i32, i32, dp, dp, dp, dp],
                  "wcsph_ref": [i64, dp, dp, dp, dp, dp, dp, dp, i32, dp, dp, dp, dp, dp, dp]}
    for fn, args in signatures.items():
        if hasattr(lib, fn):  # step_ref.c's library holds all three, density_ref.c's one
            getattr(lib, fn).argtypes, getattr(lib, fn).restype = args, i32
    return lib, cmd, ""


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


class CReference:
    """sphlab/data/density_ref.c, compiled into a temporary directory and called with ctypes,
    beside a scalar build of the same source for the self-check (:meth:`check_vectorised`);
    and sphlab/data/step_ref.c, the whole-step references, built with the same flags (and
    scalar, for their own gain) on first use, since only the lattice cases need them."""

    def __init__(self, lib, tmp, command: list[str], scalar=None, step_build=None):
        self._lib, self._tmp, self.command = lib, tmp, command  # tmp lives as long as lib
        self._scalar = scalar
        self._step_build, self._step_libs = step_build, {}  # (cc, flags, scalar flags, where)
        self.steps_why = "no compiler given" if step_build is None else ""
        self.vector_gain: float | None = None

    @property
    def tuned(self) -> bool:
        return self.vector_gain is not None and self.vector_gain >= VECTOR_GAIN

    @property
    def has_steps(self) -> bool:
        """Whether step_ref.c compiled (compiling it now if not yet tried; else see steps_why)."""
        return self._steps() is not None

    def _steps(self, scalar: bool = False):
        """step_ref.c's library, or its scalar build; None if it is missing or did not compile."""
        if self._step_build is None:
            return None
        if scalar not in self._step_libs:
            cc, flags, scalar_flags, where = self._step_build
            if not STEP_SOURCE.exists():
                lib, why = None, f"{STEP_SOURCE} not found"
            else:
                lib, cmd, why = _compile(cc, scalar_flags if scalar else flags, where,
                                         "step_scalar" if scalar else "step_ref", STEP_SOURCE)
                why = why and f"the step reference did not compile: {' '.join(cmd)}: {why}"
            self._step_libs[scalar] = lib
            if not scalar:
                self.steps_why = why
        return self._step_libs[scalar]

    @classmethod
    def build(cls) -> tuple["CReference | None", str]:
        """(the reference, '') or (None, why it is missing). $CFLAGS follow sphlab's flags, so
        that a user's flag wins where the two disagree."""
        if not C_SOURCE.exists():
            return None, f"{C_SOURCE} not found (sphlab installed without its source tree)"
        cc, why = _c_command()
        if cc is None:
            return None, why
        try:
            user = shlex.split(os.environ.get("CFLAGS", ""))
        except ValueError as exc:
            return None, f"CFLAGS={os.environ['CFLAGS']!r}: {exc}"
        tmp = tempfile.TemporaryDirectory(prefix="sphlab-bench-")
        where = Path(tmp.name)
        lib, cmd, why = _compile(cc, C_FLAGS + user, where, "density_ref")
        if lib is None:
            return None, f"the C reference did not compile: {' '.join(cmd)}: {why}"
        scalar_flags = [f for f in C_FLAGS if f != "-fopenmp-simd"] + SCALAR_FLAGS[_family(cc)]
        scalar, _, _ = _compile(cc, scalar_flags + user, where, "density_scalar")
        return cls(lib, tmp, cmd, scalar, (cc, C_FLAGS + user, scalar_flags + user, where)), ""

    def check_vectorised(self, n: int = 100_000, reps: int = 7) -> str:
        """Time density only against the scalar build on the same particles; '' when the
        reference is vectorised (>= VECTOR_GAIN), else the note that says its ratios flatter."""
        if self._scalar is None:
            return "the C reference's scalar build failed: whether it is vectorised is unchecked"
        x, y, m = lattice(n)
        vec = self.run(x, y, m, 1.0, reps)
        sca = CReference(self._scalar, None, []).run(x, y, m, 1.0, reps)
        self.vector_gain = float(sca["density_s"] / vec["density_s"])
        if self.tuned:
            return ""
        return (f"the C reference is not vectorised on this machine: its density pass is "
                f"{self.vector_gain:.2f}x its scalar build (< {VECTOR_GAIN:g}x), so every ratio "
                f"to C marked * flatters sphlab")

    def run(self, x, y, m, h: float, reps: int) -> dict:
        """Median seconds of search + density and of density only, the pairs, and rho."""
        x, y, m = (np.ascontiguousarray(a, dtype=np.float64) for a in (x, y, m))
        rho, out = np.empty(x.size), np.zeros(3)
        if self._lib.density_ref(x.size, _ptr(x), _ptr(y), _ptr(m), h, reps, _ptr(rho), _ptr(out)):
            raise MemoryError("the C reference could not allocate its arrays")
        return {"search_density_s": out[0], "density_s": out[1], "pairs": int(out[2]), "rho": rho,
                "vectorised": self.tuned if self.vector_gain is not None else None}

    def corrector(self, inputs: dict, n_iter: int, reps: int = 1, scalar: bool = False) -> dict:
        """step_ref.c's corrector_ref on :func:`c_inputs` of a density-homogenisation state:
        median seconds of one iteration (of ``reps`` calls of ``n_iter``, each from the
        state's velocities), the list's entries, its largest shift, and v, rho after them."""
        n = inputs["x"].size
        vx, vy, rho, out = np.empty(n), np.empty(n), np.empty(n), np.zeros(3)
        lib = self._steps(scalar)
        a = [_ptr(inputs[k]) for k in ("x", "y", "m", "vx", "vy", "box", "prm")]
        if lib.corrector_ref(n, *a, n_iter, reps, _ptr(vx), _ptr(vy), _ptr(rho), _ptr(out)):
            raise MemoryError("the C corrector reference could not allocate its arrays")
        return {"seconds": out[0], "pairs": int(out[1]), "shift": out[2], "vx": vx, "vy": vy,
                "rho": rho}

    def wcsph(self, inputs: dict, steps: int = 1, scalar: bool = False) -> dict:
        """step_ref.c's wcsph_ref on :func:`c_inputs` of a WCSPH state: median seconds of a
        step (of ``steps`` from the state), the list's entries, its largest shift, and the
        state after them (positions not wrapped into the box)."""
        n = inputs["x"].size
        res, out = {k: np.empty(n) for k in ("x", "y", "vx", "vy", "rho")}, np.zeros(3)
        lib = self._steps(scalar)
        a = [_ptr(inputs[k]) for k in ("x", "y", "m", "vx", "vy", "box", "prm")]
        if lib.wcsph_ref(n, *a, steps, *(_ptr(res[k]) for k in ("x", "y", "vx", "vy", "rho")),
                         _ptr(out)):
            raise MemoryError("the C WCSPH reference could not allocate its arrays")
        return {"seconds": out[0], "pairs": int(out[1]), "shift": out[2], **res}


# ---------------------------------------------------------------------------------------------
# sphlab's summation density on the workload


def density_engine():
    """sphlab's M4 kernel and density pass, bound exactly as a run binds them (State.passes)."""
    from .registry import registries
    from .specialize import engine_passes

    regs = registries()
    kernel = regs["kernel"].get("m4")()
    passes = engine_passes(kernel, regs["wall_model"].get("normal_only")(),
                           regs["viscosity"].get("none")())
    return kernel, passes.density_pass


def sphlab_density(x, y, m, h: float, reps: int, engine=None, cref=None):
    """Median seconds of NeighborList.update + density_pass, and of density_pass alone.

    The kernel enters through per-particle tensors G = I / h and sigma det G = sigma / h^2,
    as in DensityHomogenization.density; the list has no skin (cutoff = the support 2h).
    With ``cref``, each repeat also runs the C reference once, so that both see the same load
    on a shared machine; returns (sphlab's figures, the C reference's figures or None).
    """
    from .neighbors import NeighborList

    kernel, density_pass = engine or density_engine()
    n, origin, period = x.size, np.zeros(2), np.zeros(2)
    g = (np.full(n, 1.0 / h), np.zeros(n), np.zeros(n), np.full(n, 1.0 / h))
    sdet, rho, w0 = np.full(n, kernel.sigma / (h * h)), np.empty(n), kernel.shape(0.0)
    nl = NeighborList(kernel.support * h).allocate(x, y, origin, period)

    def density():
        density_pass(w0, Kern.of(True, sdet, *g), nl.rows, x, y, period, m, n, rho)

    def search_density():
        nl.update(x, y, origin, period, force=True)
        density()

    search_density()  # compiles, or loads from the cache
    keys = ("search_density_s", "density_s")
    mine, theirs, c = {k: [] for k in keys}, {k: [] for k in keys}, None
    for _ in range(reps):
        if cref is not None:
            c = cref.run(x, y, m, h, 1)
            for k in keys:
                theirs[k].append(c[k])
        mine["search_density_s"].append(_timed(search_density))
        mine["density_s"].append(_timed(density))
    out = {k: statistics.median(v) for k, v in mine.items()}
    out.update(pairs=int(nl.counts.sum()) + n, rho=rho.copy())
    if c is not None:
        c.update({k: statistics.median(v) for k, v in theirs.items()})
    return out, c


def _density_record(case, n, h, threads, seconds, pairs, reps, c, c_seconds, rel) -> dict:
    rec = {"case": case, "n_particles": n, "h_over_dx": h, "threads": threads,
           "seconds": seconds, "pairs_per_s": pairs / seconds, "pairs": pairs,
           "pairs_per_particle": round(pairs / n, 2), "repeats": reps, "load_avg": _load()}
    if c is not None:
        rec.update(c_ref_seconds=c_seconds, c_ref_pairs_per_s=c["pairs"] / c_seconds,
                   ratio_to_c=c_seconds / seconds, c_ref_max_rel_diff=rel,
                   c_ref_pairs=c["pairs"], c_ref_vectorised=c.get("vectorised"))
    return rec


def density_cases(sizes, hs, two_threads, cref, quick) -> list[dict]:
    """Search + density and density only, 1 thread, and 2 threads for the (n, h) listed."""
    out, engine = [], density_engine()
    for n in sizes:
        x, y, m = lattice(n)
        for h in hs:
            reps = _repeats(n, quick)
            for threads in [1] + ([2] if (n, h) in two_threads and _cores() >= 2 else []):
                numba.set_num_threads(threads)
                s, c = sphlab_density(x, y, m, h, reps, engine, cref)
                rel = float(np.max(np.abs(s["rho"] - c["rho"]) / c["rho"])) if c else None
                for case, key in ((SEARCH, "search_density_s"), (DENSITY, "density_s")):
                    out.append(_density_record(case, x.size, h, threads, s[key], s["pairs"],
                                               reps, c, c[key] if c else None, rel))
                _progress(out[-2:])
    numba.set_num_threads(1)
    return out


def _cores() -> int:
    return min(os.cpu_count() or 1, numba.config.NUMBA_NUM_THREADS)


# ---------------------------------------------------------------------------------------------
# The Rayleigh scene: one scheme step, one corrector iteration


def _scaled_overrides(n_target: int | None, extra: list[str]) -> list[str]:
    """Overrides that scale the Rayleigh strip (length and height together) to ~n_target fluid."""
    from .config import load_config

    if n_target is None:
        return list(extra)
    scene = load_config(RAYLEIGH, list(extra)).scene
    s = math.sqrt(n_target / ((scene.length / scene.dx) * (scene.height / scene.dx)))
    return [*extra, f"scene.length={scene.length * s:.6g}", f"scene.height={scene.height * s:.6g}"]


class TurningAxes:
    """Bench's stand-in for a flow-following orientation strategy: each major axis along the
    circle about the particles' centre through it, the whole field turned 0.001 rad a step,
    so that neighbours' axes differ as in a curved flow and G changes every step."""

    def __init__(self, state):
        p = state.p
        self.base = np.arctan2(p.y - p.y.mean(), p.x - p.x.mean()) + 0.5 * math.pi
        self.turn = 0.0

    def update(self, state) -> None:
        state.p.theta[:] = self.base + self.turn
        self.turn += 0.001


def rayleigh_state(n_target: int | None = None, extra: list[str] = (), turning: bool = False):
    """(scheme, state) as :func:`sphlab.run.simulate` builds them, before any relaxation;
    ``turning``: with :class:`TurningAxes` for the orientation strategy."""
    from .config import load_config
    from .run import assemble
    from .state import State

    cfg = load_config(RAYLEIGH, _scaled_overrides(n_target, list(extra)))
    plugins = assemble(cfg)
    scheme = plugins["scheme"]
    st = State.from_plugins(plugins, rng=np.random.default_rng(cfg.seed))
    if turning:
        st.orientation = TurningAxes(st)
        st.orientation.update(st)
        st.update_tensor()
    scheme.prepare(st)
    return scheme, st


def _corrector(scheme, st):
    """The scheme's N corrector iterations as a run does them (one compiled call), at today's
    positions; returns (function, N, its velocities (vx, vy)) so that a repeat's time over N
    is one iteration.

    Fluid velocities start at zero each repeat and the list is not rebuilt (the shift limit is
    infinite): the tentative positions then move by the corrections alone, so every repeat
    does the same work, N density passes and N correction passes with their O(N) updates.
    """
    p, nf = st.p, st.nf
    xs, ys = p.x.copy(), p.y.copy()
    vx, vy = np.zeros(nf), np.zeros(nf)
    n_iter = scheme.params.iterations
    st.neighbors_at(xs, ys)

    def iterations():
        vx[:] = 0.0
        vy[:] = 0.0
        scheme.corrector_call(st, n_iter, vx, vy, xs, ys, math.inf)

    iterations()
    return iterations, n_iter, (vx, vy)


def _alternate(fn, reps, beside=None):
    """Median seconds of fn over ``reps`` repeats, and what ``beside()`` (the C references)
    returned, run before each repeat so that both see the same load on a shared machine."""
    mine, theirs = [], []
    for _ in range(reps):
        if beside is not None:
            theirs.append(beside())
        mine.append(_timed(fn))
    return statistics.median(mine), theirs


def _beside_c(fn, reps, cref, lat, h):
    """Median seconds of fn, and of a C density pass run before each repeat (same load)."""
    t, cs = _alternate(fn, reps, (lambda: cref.run(*lat, h, 1)) if cref is not None else None)
    if not cs:
        return t, None
    return t, dict(cs[-1], density_s=statistics.median(c["density_s"] for c in cs))


def _c_fields(rec, c, rate) -> None:
    """C density passes per particle (on a lattice of as many particles) beside sphlab's rate."""
    if c is None:
        return
    c_pp = c["density_s"] / c["rho"].size
    rec.update(c_ref_pairs_per_s=c["pairs"] / c["density_s"], c_ref_seconds_per_particle=c_pp,
               ratio_to_c=c_pp * rate, c_density_passes=1.0 / (c_pp * rate),
               c_ref_vectorised=c.get("vectorised"))


def step_cases(n_target, kernel_name, extra, threads, cref, quick) -> list[dict]:
    """A Rayleigh step per particle-iteration, and one corrector iteration alone."""
    numba.set_num_threads(threads)
    scheme, st = rayleigh_state(n_target, extra, turning=kernel_name == TURNING)
    nf, reps, it = st.nf, _repeats(st.nf, quick), scheme.params.iterations
    h = st.kernel.params.h / st.scene.params.dx
    lat = lattice(nf) if cref else None
    scheme.step(st)  # compiles or loads from the cache; the plate starts moving
    rebuilds = st.stats["rebuilds"]
    t_step, c_step = _beside_c(lambda: scheme.step(st), reps, cref, lat, h)
    rebuilds = (st.stats["rebuilds"] - rebuilds) / reps
    corrector, n_iter, _ = _corrector(scheme, st)
    t_corr, c_corr = _beside_c(corrector, reps, cref, lat, h)
    t_corr /= n_iter
    numba.set_num_threads(1)
    common = {"n_particles": nf, "n_total": len(st.p), "n_target": n_target, "h_over_dx": h,
              "threads": threads, "kernel": kernel_name, "repeats": reps, "load_avg": _load()}
    step = {"case": STEP, **common, "seconds": t_step, "seconds_per_particle_iteration":
            t_step / (nf * it), "particle_iterations_per_s": nf * it / t_step, "iterations": it,
            "neighbour_rebuilds_per_step": rebuilds}
    corr = {"case": CORRECTOR, **common, "seconds": t_corr, "seconds_per_particle":
            t_corr / nf, "particle_iterations_per_s": nf / t_corr}
    _c_fields(step, c_step, step["particle_iterations_per_s"])
    _c_fields(corr, c_corr, corr["particle_iterations_per_s"])
    _progress([step, corr])
    return [step, corr]


def _elliptic_available() -> bool:
    from .registry import registries

    return "elliptic" in registries()["kernel"].entries


def all_step_cases(sizes, cref, quick, notes) -> list[dict]:
    """Paper size and the scaled sizes, circular and (when installed) elliptic kernels."""
    kernels = [("m4", [])]
    if _elliptic_available():
        kernels += [("elliptic f=0.6", ELLIPTIC), (TURNING, ELLIPTIC)]
    else:
        notes.append("elliptic kernel not registered: its Rayleigh cases were skipped")
    out = []
    for name, extra in kernels:
        for n in sizes:
            out += step_cases(n, name, extra, 1, cref, quick)
    if not quick and _cores() >= 2:
        out += step_cases(100_000, "m4", [], 2, cref, quick)
    return out


# ---------------------------------------------------------------------------------------------
# Whole steps on the workload lattice, beside step_ref.c: a corrector iteration, a WCSPH step


def lattice_state(scheme_name: str, n: int, h: float, seed: int = 0, periodic: bool = True):
    """(scheme, state): ``scheme_name`` with its default parameters on the workload lattice of
    about n particles (:func:`lattice`) in its periodic box (side sqrt(n), spacing 1, no walls;
    or open), the M4 kernel at h (in spacings), Morris viscosity nu = NU (the explicit terms),
    velocities N(0, SPEED^2) per component; prepared as a run prepares it, not relaxed."""
    from .particles import Particles
    from .registry import registries
    from .scenes.base import Scene
    from .space import Domain
    from .state import State

    regs = registries()
    kernel, visc = regs["kernel"].get("m4"), regs["viscosity"].get("morris")
    scheme = regs["scheme"].get(scheme_name)()
    plugins = {"scene": Scene(), "scheme": scheme, "kernel": kernel(kernel.Params(h=h)),
               "wall_model": regs["wall_model"].get("normal_only")(),
               "viscosity": visc(visc.Params(nu=NU)),
               "orientation": regs["orientation"].get("fixed")()}
    x, y, m = lattice(n, seed)
    side = math.isqrt(x.size)
    p = Particles.allocate(x.size)
    p.x[:], p.y[:], p.m[:] = x, y, m
    p.vx[:], p.vy[:] = np.random.default_rng(seed + 1).normal(0.0, SPEED, (2, x.size))
    box = Domain((-0.5, -0.5), (side - 0.5, side - 0.5), (periodic, periodic))  # i + jitter
    st = State.from_plugins(plugins, (p, x.size, box))
    scheme.prepare(st)
    return scheme, st


def c_inputs(scheme, st) -> dict:
    """The state's particles and the scheme's numbers as step_ref.c takes them: x, y, m, v,
    box = (x0, y0, Lx, Ly) and prm (corrector_ref's or wcsph_ref's, by the scheme)."""
    p, h = st.p, st.kernel.params.h
    prm = scheme.params
    if scheme.name == "density_homogenization":
        numbers = (h, st.skin, prm.dt, scheme.strength, scheme.rho0)
    else:
        from .schemes.wcsph import DELTA_ETA2

        c, hm = scheme.c, scheme.h_mean
        numbers = (h, st.skin, prm.dt, scheme.rho0, c, prm.gamma,
                   prm.background * scheme.rho0 * (c * c), st.visc_prm.nu, st.visc_prm.eta2,
                   prm.delta * hm * c, DELTA_ETA2 * hm * hm)
    if np.any((st.period > 0) & (st.period < 2 * (2 * h + st.skin))):
        raise ValueError("step_ref.c takes one image per periodic axis: a period >= 2 cutoffs")
    f = lambda a: np.ascontiguousarray(a, dtype=np.float64).copy()  # noqa: E731
    return {"x": f(p.x), "y": f(p.y), "m": f(p.m), "vx": f(p.vx), "vy": f(p.vy),
            "box": f([*st.origin, *st.period]), "prm": f(numbers)}


def _speed_diff(cx, cy, sx, sy) -> float:
    """The largest velocity difference over the largest speed of sphlab's (sx, sy)."""
    return float(np.max(np.hypot(cx - sx, cy - sy)) / np.max(np.hypot(sx, sy)))


def _lattice_case(case: str, n: int, h: float, cref, quick: bool) -> dict:
    """One lattice case: sphlab's corrector iteration (the scheme's N in one compiled call,
    from zero velocities, over N: as :func:`_corrector`) or WCSPH step (consecutive steps after
    an untimed first), each repeat beside step_ref.c's same work on the same particles and a C
    density pass on the open lattice of as many (for ``c_density_passes``). The velocities
    are compared after the corrector's last repeat and after WCSPH's first step."""
    dh = case == LATTICE_CORRECTOR
    scheme, st = lattice_state("density_homogenization" if dh else "wcsph", n, h)
    nf, reps = st.nf, _repeats(st.nf, quick)
    steps = cref is not None and cref.has_steps
    inputs, lat, c_first, rel = c_inputs(scheme, st), lattice(nf), None, None
    if dh:
        fn, per, v = _corrector(scheme, st)
        inputs.update(vx=np.zeros(nf), vy=np.zeros(nf))  # as _corrector's repeats start
        def ref(scalar=False):
            return cref.corrector(inputs, per, 3 if scalar else 1, scalar)
    else:
        def ref(scalar=False):
            return cref.wcsph(inputs, 3 if scalar else 1, scalar)
        c_first = ref() if steps else None
        scheme.step(st)  # compiles or loads from the cache; the acceleration is then kept
        if c_first is not None:
            rel = _speed_diff(c_first["vx"], c_first["vy"], st.p.vx, st.p.vy)
        fn, per = (lambda: scheme.step(st)), 1
    rebuilds = st.stats["rebuilds"]
    beside = (lambda: (ref() if steps else None, cref.run(*lat, h, 1))) if cref else None
    t, cs = _alternate(fn, reps, beside)
    t /= per
    rec = {"case": case, "n_particles": nf, "n_total": nf, "h_over_dx": h, "threads": 1,
           "seconds": t, "seconds_per_particle": t / nf, "particle_iterations_per_s": nf / t,
           "repeats": reps, "load_avg": _load(), "list_entries": int(st.nl.counts.sum())}
    rec.update({"iterations": per} if dh else
               {"neighbour_rebuilds_per_step": (st.stats["rebuilds"] - rebuilds) / reps})
    if not cs:
        return rec
    dens = [d for _, d in cs]
    d_s = statistics.median(d["density_s"] for d in dens)
    rec.update(c_density_s=d_s, c_ref_pairs_per_s=dens[-1]["pairs"] / d_s,
               c_density_passes=t / d_s, c_ref_vectorised=dens[-1]["vectorised"])
    if not steps:
        return rec
    c_t, last = statistics.median(c["seconds"] for c, _ in cs), cs[-1][0]
    if dh:
        rel = _speed_diff(last["vx"], last["vy"], *v)
    rec.update(c_ref_seconds=c_t, c_ref_seconds_per_particle=c_t / nf, ratio_to_c=c_t / t,
               c_ref_density_passes=c_t / d_s, c_ref_max_rel_diff=rel,
               c_ref_vector_gain=(ref(scalar=True)["seconds"] / c_t  # informative: not --quick
                                  if not quick and cref._steps(scalar=True) else None),
               c_ref_list_entries=last["pairs"],
               c_ref_list_valid=bool(last["shift"] <= st.nl.rebuild_shift))
    return rec


def lattice_cases(sizes, hs, cref, quick, notes) -> list[dict]:
    """A corrector iteration and a WCSPH step on the periodic lattice at each size and h/dx,
    one thread, beside step_ref.c's (when it compiled)."""
    if cref is not None and not cref.has_steps:
        notes.append(f"the whole-step C references skipped: {cref.steps_why}")
    numba.set_num_threads(1)
    out = []
    for n in sizes:
        for h in hs:
            for case in (LATTICE_CORRECTOR, LATTICE_WCSPH):
                out.append(_lattice_case(case, n, h, cref, quick))
                _progress(out[-1:])
    return out


# ---------------------------------------------------------------------------------------------
# Subprocess cases: compile time, warm start, peak memory


def _child_first_step(t_launch: float) -> dict:
    """Launch to the end of the first time step of simulate() on configs/rayleigh.yaml."""
    from .config import load_config
    from .run import simulate

    t_import = time.time()
    dt = getattr(load_config(RAYLEIGH).scheme, "dt", 0.25)
    cfg = load_config(RAYLEIGH, [f"run.t_end={2 * dt}", f"run.sample_every={dt}",
                                 "run.figures=false", "run.snapshots=0"])
    marks: list[float] = []
    res = simulate(cfg, progress=lambda fraction, text: marks.append(time.time()))
    return {"import_s": t_import - t_launch, "first_step_s": marks[0] - t_launch,
            "compile_time_s": res.metrics.get("compile_time_s"), "status": res.metrics["status"],
            "n_particles": res.metrics["n_particles"]}


def _peak_rss() -> int:
    """This process's peak resident memory in bytes.

    Linux's VmHWM, not ru_maxrss: ru_maxrss survives exec, so a child of a large bench process
    would report its parent's peak.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    scale = 1 if sys.platform == "darwin" else 1024  # bytes on macOS, KiB elsewhere
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


def _child_memory(n: int) -> dict:
    """Peak memory of building the Rayleigh scene with ~n fluid particles and one step.

    tracemalloc sees numpy's arrays (not numba's internal ones): it starts after the imports,
    which it would otherwise slow down many times over; the resident peak counts everything.
    """
    import tracemalloc

    from . import config, run, state  # noqa: F401  (imported before tracing starts)

    tracemalloc.start()
    scheme, st = rayleigh_state(n or None)
    scheme.step(st)
    peak = tracemalloc.get_traced_memory()[1]
    return {"n_particles": st.nf, "n_total": len(st.p), "peak_rss_bytes": _peak_rss(),
            "tracemalloc_peak_bytes": peak}


def _run_child(args: list[str], env=None, timeout: float = 600) -> tuple[dict, float]:
    t0 = time.time()
    done = subprocess.run([sys.executable, "-m", "sphlab.bench", "_child", *args, repr(t0)],
                          capture_output=True, text=True, env=env, timeout=timeout)
    wall = time.time() - t0
    if done.returncode:
        raise RuntimeError(f"bench child {args} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1]), wall


def _cli_one_step(env) -> float:
    """Wall time of a one-step `sphlab run configs/rayleigh.yaml` (relaxation included)."""
    with tempfile.TemporaryDirectory(prefix="sphlab-bench-run-") as out:
        cmd = [sys.executable, "-m", "sphlab.cli", "run", str(RAYLEIGH), "--out", out,
               "--no-progress", "--set", "run.t_end=0.25", "--set", "run.figures=false",
               "--set", "run.snapshots=0"]
        t0 = time.time()
        done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
        if done.returncode:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")
        return time.time() - t0


def compile_cases() -> list[dict]:
    """Cold (empty numba and sphlab caches) and warm (populated) starts, in subprocesses."""
    out = []
    with tempfile.TemporaryDirectory(prefix="sphlab-bench-cache-") as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": f"{tmp}/numba", "SPHLAB_CACHE_DIR": f"{tmp}/sphlab"}
        for case in (COLD, WARM):
            r, _ = _run_child(["first-step"], env)
            out.append({"case": case, "n_particles": r["n_particles"], "h_over_dx": 1.0,
                        "threads": 1, "seconds": r["first_step_s"], "import_s": r["import_s"],
                        "compile_time_s": r["compile_time_s"], "particle_iterations_per_s": None,
                        "load_avg": _load()})
            _progress(out[-1:])
        out.append({"case": "warm `sphlab run`, one step", "n_particles": out[-1]["n_particles"],
                    "h_over_dx": 1.0, "threads": 1, "seconds": _cli_one_step(env),
                    "particle_iterations_per_s": None, "load_avg": _load()})
        _progress(out[-1:])
    return out


def memory_cases(n_big: int) -> list[dict]:
    """Peak RSS at ~n_big fluid particles; per particle from the difference to the paper size."""
    small, _ = _run_child(["memory", "0"])
    big, wall = _run_child(["memory", str(n_big)])
    per = (big["peak_rss_bytes"] - small["peak_rss_bytes"]) / (big["n_total"] - small["n_total"])
    rec = {"case": MEMORY, "n_particles": big["n_particles"],
           "n_total": big["n_total"], "h_over_dx": 1.0, "threads": 1, "seconds": wall,
           "particle_iterations_per_s": None, "peak_rss_bytes": big["peak_rss_bytes"],
           "baseline_rss_bytes": small["peak_rss_bytes"], "bytes_per_particle": per,
           "tracemalloc_peak_bytes": big["tracemalloc_peak_bytes"], "load_avg": _load()}
    _progress([rec])
    return [rec]


def _child_main(argv: list[str]) -> int:
    what, arg, t_launch = argv[0], argv[1] if len(argv) > 2 else "", float(argv[-1])
    numba.set_num_threads(1)
    result = _child_first_step(t_launch) if what == "first-step" else _child_memory(int(arg))
    print(json.dumps(result))
    return 0


# ---------------------------------------------------------------------------------------------
# Report


_T0 = time.time()


def _progress(records) -> None:
    """One line per finished case on stderr, so that a long bench shows where it is."""
    for r in records:
        label = r["case"] + (f" ({r['kernel']})" if r.get("kernel") else "")
        print(f"  [{time.time() - _T0:5.0f} s] {label}, N={r['n_particles']}, "
              f"h/dx={r['h_over_dx']}, threads={r['threads']}: {r['seconds']:.4g} s",
              file=sys.stderr, flush=True)


def _fmt(v, spec=".3g") -> str:
    return "-" if v is None else format(v, spec)


def _mark(r: dict) -> str:
    """'*' beside a figure measured against a C reference that is not vectorised here."""
    return "*" if r.get("c_ref_vectorised") is False else ""


def _row(r: dict) -> str:
    """A markdown row; the Rayleigh cases' C rate is C density passes x particles per second,
    the lattice cases' the C reference's own (its cost in C density passes in brackets)."""
    pairs = r.get("pairs_per_s")
    rate = pairs or r.get("particle_iterations_per_s")
    unit = "pairs/s" if pairs else "p-it/s" if rate else ""
    c = r.get("c_ref_pairs_per_s") if pairs else r.get("c_ref_seconds_per_particle")
    c = c if pairs or c is None else 1.0 / c
    label = r["case"] + (f" ({r['kernel']})" if r.get("kernel") else "")
    own = f" (C {r['c_ref_density_passes']:.1f})" if "c_ref_density_passes" in r else ""
    return (f"| {label} | {r['n_particles']} | {r['h_over_dx']} | {r['threads']} | "
            f"{_fmt(r['seconds'])} | {_fmt(rate, '.3e')} {unit} | {_fmt(c, '.3e')} | "
            f"{_fmt(r.get('ratio_to_c'), '.3f')}{_mark(r)} | "
            f"{_fmt(r.get('c_density_passes'), '.1f')}{_mark(r)}{own} | "
            f"{_fmt(r.get('load_avg'))} |")


HEADER = ("| case | N | h/dx | threads | seconds | sphlab rate | C rate | ratio to C | "
          "C density passes | load |\n" + "| --- " * 10 + "|")


def _find(cases, case, threads=1, **match):
    return [r for r in cases if r["case"] == case and r["threads"] == threads
            and all(r.get(k) == v for k, v in match.items())]


def _verdict(ok: bool) -> str:
    return "met" if ok else "missed"


def targets(cases) -> list[str]:
    """Issue 6's targets and issue 26's, each with the measured figure and 'met' or 'missed'."""
    lines = [f"search + density >= 0.8 x C at N={r['n_particles']}, h/dx={r['h_over_dx']}: "
             f"{r['ratio_to_c']:.2f}{_mark(r)} ({_verdict(r['ratio_to_c'] >= 0.8)})"
             for r in _find(cases, SEARCH) if r["n_particles"] >= 50_000 and "ratio_to_c" in r]
    corr = {r["n_target"]: r for r in _find(cases, CORRECTOR, kernel="m4")}
    ref = corr.get(100_000)
    if ref and "c_density_passes" in ref:
        cp = ref["c_density_passes"]
        lines.append(f"corrector iteration <= 2.5 C density passes per particle at "
                     f"N={ref['n_particles']}: {cp:.2f}{_mark(ref)} ({_verdict(cp <= 2.5)})")
    for size in (None, 2000):
        if ref and size in corr:
            f = corr[size]["seconds_per_particle"] / ref["seconds_per_particle"]
            lines.append(f"corrector iteration per particle at N={corr[size]['n_particles']} "
                         f"<= 1.5 x N={ref['n_particles']}: {f:.2f} ({_verdict(f <= 1.5)})")
    for name in ("elliptic f=0.6", TURNING):
        ell = {r["n_target"]: r for r in _find(cases, CORRECTOR, kernel=name)}.get(100_000)
        if ref and ell:
            f = ell["seconds"] / ref["seconds"]
            lines.append(f"corrector iteration, {name} / m4 <= 2.0 at N={ref['n_particles']}: "
                         f"{f:.2f} ({_verdict(f <= 2.0)})")
    for r in _find(cases, LATTICE_CORRECTOR):
        if "c_density_passes" in r:
            cp = r["c_density_passes"]
            own = (f"; the C iteration {r['c_ref_density_passes']:.2f}, sphlab "
                   f"{r['ratio_to_c']:.2f}{_mark(r)} x C" if "ratio_to_c" in r else "")
            lines.append(f"corrector iteration, periodic lattice, <= 2.5 C density passes at "
                         f"N={r['n_particles']}, h/dx={r['h_over_dx']}: {cp:.2f}{_mark(r)} "
                         f"({_verdict(cp <= 2.5)}{own})")
    for r in _find(cases, LATTICE_WCSPH):
        if "ratio_to_c" in r:
            q = r["ratio_to_c"]
            lines.append(f"wcsph step >= 0.5 x the C step at N={r['n_particles']}, "
                         f"h/dx={r['h_over_dx']}: {q:.2f}{_mark(r)} ({_verdict(q >= 0.5)})")
    steps = [r for r in _find(cases, STEP, kernel="m4") if (r["n_target"] or 0) >= 10_000]
    if len(steps) >= 2:
        cost = [r["seconds_per_particle_iteration"] for r in steps]
        lines.append(f"step cost per particle-iteration within 1.5 x from "
                     f"N={steps[0]['n_particles']} to {steps[-1]['n_particles']}: max/min "
                     f"{max(cost) / min(cost):.2f} "
                     f"({_verdict(max(cost) / min(cost) <= 1.5)})")
    for r in _find(cases, MEMORY):
        gib = r["peak_rss_bytes"] / 2**30
        lines.append(f"N={r['n_particles']} in 2 GiB: peak RSS {gib:.2f} GiB "
                     f"({_verdict(gib <= 2)})")
    for r in _find(cases, WARM):
        lines.append(f"warm start to the first time step < 3 s: {r['seconds']:.2f} s "
                     f"({_verdict(r['seconds'] < 3)})")
    return lines


def bench_main(args) -> int:
    """`sphlab bench [--quick] [--json FILE]`; leaves numba's thread count as it found it."""
    threads = numba.get_num_threads()
    try:
        return _bench(args)
    finally:
        numba.set_num_threads(threads)


def _bench(args) -> int:
    quick, notes, t0 = args.quick, [], time.time()
    out = Path(args.json) if args.json else None
    if out is not None and not out.parent.is_dir():  # before minutes of measuring, not after
        raise UserError(f"--json {args.json}: no such directory {str(out.parent)!r}")
    if getattr(args, "versus", None):
        from .bench_versus import versus_main

        return versus_main(args.versus, quick, out)
    if _load() > 1.0:
        notes.append(f"load average {_load()} at the start: other processes share the cores, "
                     "so every figure is slower than on an idle machine (the ratios less so)")
    numba.set_num_threads(1)
    cref, why = CReference.build()
    if why:
        notes.append(f"C reference skipped: {why}")
    elif (untuned := cref.check_vectorised(10_000 if quick else 100_000)):
        notes.append(untuned)
    command = " ".join(cref.command) if cref else "none"
    if cref is not None and cref.vector_gain is not None:
        command += f" (vectorised: {cref.vector_gain:.2f}x its scalar build)"
    packed, why_scalar = vector_check.check()
    if why_scalar:
        notes.append(why_scalar)
    mine = "" if packed is None else f"; sphlab's density loop: {packed} packed AVX instructions"
    print(f"sphlab bench{' --quick' if quick else ''}: {_cores()} cores, numba "
          f"{numba.__version__}, load {_load()}; C reference: {command}{mine}",
          file=sys.stderr)
    if quick:
        cases = density_cases([10_000], [1.0, 1.3], {(10_000, 1.0)}, cref, quick)
    else:
        cases = density_cases([10_000, 100_000, 1_000_000], [1.0, 1.3],
                              {(100_000, 1.0), (1_000_000, 1.3)}, cref, quick)
    if RAYLEIGH.exists():
        sizes = [None] if quick else [None, 2000, 10_000, 100_000, 1_000_000]
        cases += all_step_cases(sizes, cref, quick, notes)
    else:
        notes.append(f"{RAYLEIGH} not found: the Rayleigh, compile and memory cases were skipped")
    cases += lattice_cases([100_000] + ([] if quick else [1_000_000]),
                           [1.0] if quick else [1.0, 1.3], cref, quick, notes)
    if RAYLEIGH.exists() and not quick:
        cases += compile_cases() + memory_cases(1_000_000)
    print(HEADER)
    for r in cases:
        print(_row(r))
    print("\nTargets (issues 6 and 26, 1 thread):")
    for line in targets(cases) or ["(none of the targets' sizes is measured with --quick)"]:
        print(f"- {line}")
    for line in notes:
        print(f"note: {line}")
    print(f"bench took {time.time() - t0:.0f} s", file=sys.stderr)
    if out is not None:
        try:
            out.write_text(json.dumps(cases, indent=1) + "\n")
        except OSError as exc:
            raise UserError(f"--json {args.json}: cannot write: {exc.strerror}") from None
    return 0


if __name__ == "__main__":
    sys.exit(_child_main(sys.argv[2:]) if sys.argv[1:2] == ["_child"] else 2)
