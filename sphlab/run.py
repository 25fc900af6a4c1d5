"""One run: assemble the plugins a config names, relax, step to t_end, sample, measure.

:func:`simulate` returns everything in memory; :func:`run_to_dir` writes it to a run directory
(sphlab.output). A run that the stability monitor stops is a result (status 'unstable', with
the reason), an exception inside a plugin is a 'failed' run with its traceback: neither raises.
"""

from __future__ import annotations

import re
import time
import traceback
from dataclasses import dataclass, field

import numba
import numpy as np

from . import __version__, limits
from .config import to_dict
from .diagnostics.sampled import diagnostics
from .errors import PluginError, Unstable, UserError
from .monitor import StabilityMonitor, monitor_params, profile_noise
from .registry import refuse_mismatched_numbers, registries
from .scenes.base import RunRecord
from .state import State


# metrics.json's keys that depend on the machine, its load and the compile cache, not on the
# physics: what a comparison of two runs' bits leaves out (docs/determinism.md)
MACHINE_KEYS = ("wall_time_s", "compile_time_s", "relax_time_s", "loop_time_s", "setup_time_s",
                "particle_steps_per_s", "compilations")
PROFILE_NAME = re.compile(r"[a-z][a-z0-9_]*")  # a scene's extra profile: a file name's part


@dataclass
class RunResult:
    metrics: dict
    samples: list = field(default_factory=list)  # [(t, centres, u), ...]
    extra: dict = field(default_factory=dict)  # name -> (coordinate, [(t, centres, values), ...])
    timeseries: list = field(default_factory=list)  # one dict per sample
    snapshots: list = field(default_factory=list)  # [(t, {field: array}), ...]
    traceback: str = ""
    probes: list = field(default_factory=list)  # the diagnostics sampled (not written)
    measures: dict = field(default_factory=dict)  # the scene's own part of metrics


def assemble(cfg, sizes: bool = True):
    """Plugins from the config, checked against each other; one UserError lists every problem.

    Checked here, before anything runs (``sphlab validate`` and a study's validation call this
    too): numbers that are not finite (no parameter means anything at inf or nan; only the
    stability monitor's bounds may be inf, "no bound"), a scheme's ``incompatible`` plugin
    choices, each plugin's :meth:`sphlab.registry.Plugin.check` against the others, the run's
    duration against dt, and with ``sizes`` its particle count and memory (sphlab.limits).
    """
    regs = registries()
    plugins = {fam: regs[fam].create(getattr(cfg, fam)) for fam in regs if hasattr(cfg, fam)}
    problems = []

    def finite(node, key):
        if isinstance(node, dict):
            for k, v in node.items():
                finite(v, f"{key}.{k}" if key else str(k))
        elif isinstance(node, float) and not np.isfinite(node):
            if not (np.isinf(node) and key.startswith("run.monitor.")):
                problems.append(f"{key}: {node} is not allowed: the value must be a finite number")

    finite(cfg.model_dump(), "")
    scheme = plugins.get("scheme")
    for family, why in getattr(scheme, "incompatible", {}).items():
        name = getattr(getattr(cfg, family, None), "name", None)
        if name in why:
            problems.append(f"{family}.name: {name!r} cannot be used with scheme "
                            f"{scheme.name!r}: {why[name]}")
    scene = plugins.get("scene")
    frame = getattr(getattr(scene, "params", None), "frame_velocity", 0.0)
    if frame and not getattr(scene, "boostable", False):
        problems.append(f"scene.frame_velocity: {frame:g} is not allowed for scene "
                        f"{scene.name!r}: it does not implement a moving frame; use 0")
    # The checks compute with the values: they run only once the values are finite.
    sound = not problems
    for family, plugin in (plugins.items() if sound else ()):
        try:
            problems.extend(plugin.check(plugins))
        except Exception as exc:  # a bug in the plugin, not the user's mistake
            raise PluginError(f"{family} {plugin.name!r}: check() raised "
                              f"{type(exc).__name__}: {exc}") from exc
    if sound:
        refuse_mismatched_numbers(plugins)  # the plugin author's to fix, not the user's
        duration, size = _limits(cfg, plugins, sizes, others=bool(problems))
        # a run too big to allocate is the first thing to fix, and said alone: the other
        # checks' advice (kernel.h for a tiny scene.dx, say) would make it bigger still
        problems = size or duration + problems
    if problems:
        raise UserError(problems)
    return plugins


def _limits(cfg, plugins, sizes: bool, others: bool) -> tuple[list[str], list[str]]:
    """The duration and size guards (sphlab.limits; the size builds the scene coarsely):
    beside other problems of the plugins (a kernel.h out of range with a tiny scene.dx, say)
    they still speak, but a scene those problems keep from building is left to them."""
    try:
        return limits.check(cfg, plugins, size=sizes)
    except Exception:
        if others:
            return [], []
        raise


def _sample(st, scheme, U, probes) -> tuple[tuple, dict]:
    """The profile and the time-series row at x(t): what the monitor needs (escaped particles,
    profile noise) and every installed diagnostic's numbers (sphlab.diagnostics.sampled)."""
    scheme.density(st, st.p.x, st.p.y)  # at x(t), not at the last tentative positions
    centers, u = st.scene.profile(st)
    row = {"t": st.t, "step": st.step}
    for probe in probes:
        row.update(probe.sample(st, scheme))
    row.update(escaped=st.scene.escaped(st), noise=profile_noise(u, U))
    return (st.t, centers, u), row


def _snapshot(st) -> dict:
    g = dict(zip(("g00", "g01", "g10", "g11"), st.g))  # the kernel tensor G of each particle
    return {k: v.copy() for k, v in (st.p.arrays() | g).items()}


@dataclass
class _Plan:
    """When things happen in a run, in steps."""

    n_steps: int
    sample_stride: int
    snap_steps: set


def _plan(cfg, plugins, dt) -> _Plan:
    t_end, every = cfg.run.t_end, cfg.run.sample_every
    if not (t_end and every):  # the scene's own duration only where the config is silent
        own_t, own_every = plugins["scene"].duration(plugins)
        t_end, every = t_end or own_t, every or own_every
    n = max(int(round(t_end / dt)), 1)
    k = cfg.run.snapshots
    return _Plan(n, max(int(round(every / dt)), 1),
                 {int(round(i * n / k)) for i in range(1, k + 1)} if k else set())


def simulate(cfg, progress=None, plugins: dict | None = None) -> RunResult:
    """Run a validated config. ``progress(fraction, text)`` is called as the run advances.
    ``plugins`` (family -> instance, every family) replaces the config's plugin sections:
    the checks of :mod:`sphlab.testing` run a plugin instance that need not be installed."""
    numba.set_num_threads(min(cfg.run.threads, numba.config.NUMBA_NUM_THREADS))
    # validated at the edge (sphlab run, validate, a study's validation) with the size guards;
    # here, in what may be a worker sharing its memory with other runs, without them
    if plugins is None:
        plugins = assemble(cfg, sizes=False)
    else:  # sphlab.testing's instances skip assemble, not this check
        refuse_mismatched_numbers(plugins)
    scheme, scene = plugins["scheme"], plugins["scene"]
    res = RunResult(metrics={"status": "ok", "status_reason": "", "sphlab_version": __version__},
                    probes=diagnostics())
    st, clock = None, _Clock()
    monitor = StabilityMonitor(monitor_params(cfg.run.monitor, scene), scene.reference_speed())
    try:
        plan = _plan(cfg, plugins, scheme.dt)
        st = State.from_plugins(plugins, rng=np.random.default_rng(cfg.seed))
        res.metrics.update(n_particles=int(st.nf), n_wall_particles=int(len(st.p) - st.nf))
        _advance(cfg, scheme, st, plan, res, clock, monitor, progress)
    except Unstable as exc:
        res.metrics.update(status="unstable", status_reason=str(exc))
    except UserError:
        clock.stop()
        raise
    except Exception as exc:  # a plugin's bug must not take a study down with it
        res.metrics.update(status="failed", status_reason=f"{type(exc).__name__}: {exc}")
        res.traceback = traceback.format_exc()
    if st is not None and res.metrics["status"] != "failed":
        res.metrics.update(scheme.summary(st))
    steps = st.step if st is not None else 0
    nf = st.nf if st is not None else 0
    res.metrics.update({
        "n_steps": int(steps), "t_end": float(st.t if st is not None else 0.0), "dt": scheme.dt,
        "neighbor_rebuilds": st.stats["rebuilds"] if st is not None else 0,
    })
    profiles = {name: samples for name, (_, samples) in res.extra.items()}
    _finish(res, RunRecord(res.samples, plugins["viscosity"].nu, res.timeseries, st, plugins,
                           profiles), monitor)
    res.metrics.update(clock.metrics(nf * steps))  # the whole run, the measures included
    return res


class _CompileTimer(numba.core.event.Listener):
    """Numba's own compile events: the seconds spent compiling so far and how many functions
    (a function compiled inside another's compilation counted once; a cache load is no event).
    Workers run one run per process and thread, so every event seen is this run's."""

    def __init__(self):
        self.depth, self.seconds, self.count, self._t = 0, 0.0, 0, 0.0

    def on_start(self, event):
        if self.depth == 0:
            self._t = time.perf_counter()
        self.depth += 1

    def on_end(self, event):
        self.depth -= 1
        if self.depth == 0:
            self.seconds += time.perf_counter() - self._t
            self.count += 1


class _Clock:
    """Where a run's time goes. ``wall_time_s`` is the whole run; ``relax_time_s`` and
    ``loop_time_s`` are the relaxation and the time loop without compilation, which is
    ``compile_time_s``: numba's compile events wherever they happen (a function first called at
    step 300 included), plus the first steps' excess over the steps after them (loading compiled
    code from the cache, which numba reports no event for). ``setup_time_s`` is the rest:
    building the scene, the first sample, the measures, and on a cold cache the compilation of
    what the steps do not compile (the neighbour search, the diagnostics). ``compilations``
    counts the functions compiled in the whole run: 0 on a warm cache. ``particle_steps_per_s``
    is the time loop's rate, so that the cost of a method never includes compilation."""

    FIRST = 5  # loop steps timed one by one

    def __init__(self):
        self.t0 = time.perf_counter()
        self.compile = self.relax = self.loop = 0.0
        self.timer = _CompileTimer()
        numba.core.event.register("numba:compile", self.timer)
        self.listening = True

    def compiling(self) -> float:
        """Seconds compiled since the run started (read before and after a phase)."""
        return self.timer.seconds

    @staticmethod
    def excess(first: list) -> float:
        """The first step's time over the median of the next ones: its load (or compile) time."""
        return max(first[0] - float(np.median(first[1:])), 0.0) if len(first) >= 2 else 0.0

    def stop(self) -> None:
        """Stop listening (once: the timer is registered process-wide)."""
        if self.listening:
            numba.core.event.unregister("numba:compile", self.timer)
            self.listening = False

    def metrics(self, particle_steps: int) -> dict:
        self.stop()
        wall = time.perf_counter() - self.t0
        return {"wall_time_s": wall, "compile_time_s": float(self.compile),
                "relax_time_s": float(self.relax), "loop_time_s": float(self.loop),
                "setup_time_s": wall - self.compile - self.relax - self.loop,
                "compilations": int(self.timer.count),
                "particle_steps_per_s": particle_steps / self.loop if self.loop > 0 else 0.0}


def _relax(scheme, st, steps: int, clock: _Clock) -> None:
    """Relax in three calls, a first step, a second one and the rest (as sphlab always has, so
    that results do not depend on the timing); compilation and the first step's load excess are
    compile time."""
    t, c = [time.perf_counter()], [clock.compiling()]
    for n in (min(steps, 1), min(max(steps - 1, 0), 1), max(steps - 2, 0)):
        scheme.relax(st, n)
        t.append(time.perf_counter())
        c.append(clock.compiling())
    first, second, rest = np.diff(t) - np.diff(c)
    after = [second] + ([rest / (steps - 2)] if steps > 2 else [])
    excess = _Clock.excess([first] + after) if steps >= 2 else 0.0
    compiled = c[-1] - c[0]
    clock.compile += compiled + excess
    clock.relax = t[-1] - t[0] - compiled - excess


def _advance(cfg, scheme, st, plan, res, clock, monitor, progress) -> None:
    """Relax, set the initial flow, and step to the end, sampling and monitoring on the way."""
    U = st.scene.reference_speed()
    scheme.prepare(st)
    res.metrics.update(scheme.describe(st))
    reach = st.kernel.describe(st.scene)
    if reach.get("warnings"):
        res.metrics.setdefault("warnings", []).extend(reach.pop("warnings"))
    res.metrics.update(reach)
    monitor.rho0 = scheme.rho0
    # Relax with the kernel axes the flow will give them: otherwise an orientation strategy
    # turns every axis at once at t = 0, and the relaxed density no longer holds.
    st.scene.initial_velocity(st.p, st.nf)
    st.orientation.initialize(st)
    st.update_tensor()
    # at rest: a relaxation that kept the flow's velocity would stir the lattice with it (and
    # with the frame's velocity), so the relaxed particles would depend on U and the frame
    st.p.vx[: st.nf] = 0.0
    st.p.vy[: st.nf] = 0.0
    _relax(scheme, st, scheme.params.relax_steps, clock)
    st.scene.initial_velocity(st.p, st.nf)
    _record(st, scheme, res, U)
    t_loop, c_loop = time.perf_counter(), clock.compiling()
    first = []
    try:
        for k in range(1, plan.n_steps + 1):
            ts, cs = time.perf_counter(), clock.compiling()
            scheme.step(st)
            st.t = k * scheme.dt  # not a sum of k dt's: at dt = 0.02, t = 25 would be 24.99999...
            if k <= clock.FIRST:
                first.append(time.perf_counter() - ts - (clock.compiling() - cs))
            monitor.every_step(st)
            if k % plan.sample_stride == 0 or k == plan.n_steps:
                monitor.at_sample(st, _record(st, scheme, res, U))
                if progress:
                    progress(k / plan.n_steps, f"t={st.t:.4g}")
            if k in plan.snap_steps:
                res.snapshots.append((st.t, _snapshot(st)))
    finally:  # an unstable run's loop is timed up to where it stopped
        excess, compiled = clock.excess(first), clock.compiling() - c_loop
        clock.compile += compiled + excess
        clock.loop = time.perf_counter() - t_loop - compiled - excess


def _record(st, scheme, res, U) -> dict:
    sample, row = _sample(st, scheme, U, res.probes)
    res.samples.append(sample)
    res.timeseries.append(row)
    extra = st.scene.extra_profiles(st)
    named = {name: coord for name, (coord, _, _) in extra.items()}
    if len(res.samples) > 1 and named != {name: c for name, (c, _) in res.extra.items()}:
        raise ValueError(f"extra_profiles: {named} at t = {st.t:g}, not the names and "
                         f"coordinates of the first sample: one profile per name at every sample")
    for name, (coord, centres, values) in extra.items():
        if not (PROFILE_NAME.fullmatch(name) and PROFILE_NAME.fullmatch(coord)) or \
                len({"t", name, coord}) < 3:
            raise ValueError(f"extra_profiles: {name!r} (coordinate {coord!r}): lower case "
                             f"letters, digits and underscores, two names and neither 't'")
        res.extra.setdefault(name, (coord, []))[1].append((st.t, centres, values))
    return row


def _finish(res, record, monitor) -> None:
    """The scene's measures, the coupling check, and the run's conservation and order summaries."""
    if res.metrics["status"] != "failed" and len(res.samples) >= 2:
        try:
            res.measures = _measure(record.plugins["scene"], res, record)
            res.metrics.update(res.measures)
        except Exception as exc:
            res.metrics.update(status="failed", status_reason=f"measure: {type(exc).__name__}: {exc}")
            res.traceback = traceback.format_exc()
    elif res.metrics["status"] != "failed":
        res.metrics.setdefault("warnings", []).append(
            "no measures: the run has fewer than two samples")
    if res.metrics["status"] == "ok":
        why = monitor.decoupled(res.metrics)
        if why:
            res.metrics.update(status="decoupled", status_reason=why)
    if res.timeseries:
        for probe in res.probes:
            res.metrics.update(probe.summary(res.timeseries, record.state))
        for probe in res.probes:
            res.metrics.update(probe.annotate(res.metrics, record.state))
        res.metrics["noise_final"] = res.timeseries[-1]["noise"]


def _measure(scene, res, record) -> dict:
    """The scene's metrics as plain numbers; its warnings join the run's own."""
    out = dict(scene.measure(record))
    warnings = res.metrics.get("warnings", []) + list(out.pop("warnings", []))
    out = {k: (float(v) if isinstance(v, (float, np.floating, int, np.integer))
               and not isinstance(v, bool) else v) for k, v in out.items()}
    if warnings:
        out["warnings"] = warnings
    return out


def run_to_dir(cfg, out_dir, progress: bool = True) -> dict:
    """Simulate and write the run directory; returns the metrics."""
    from .output import write_run
    from .progress import ProgressBar

    bar = ProgressBar(f"run {cfg.scene.name}", phase="compiling (on a cold cache), building "
                      "the scene, relaxing") if progress else None
    res = simulate(cfg, bar.update if bar else None)
    if bar:
        bar.close(res.metrics["status"])
    write_run(out_dir, to_dict(cfg), res, figures=cfg.run.figures)
    return res.metrics
