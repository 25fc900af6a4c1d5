"""Run a study: expand and validate, skip what is done, execute the rest, tabulate, report."""

from __future__ import annotations

import signal
import sys
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from .. import __version__
from ..errors import UserError
from ..progress import ProgressBar
from ..registry import registry
from . import sweep
from .cluster import load_cluster_spec
from .executors import Job, execute, make_executor
from .layout import probe_writable
from .store import Store


@dataclass
class Outcome:
    out: Path
    points: int
    runs: int
    already: int
    counts: dict = field(default_factory=dict)  # status -> number among the runs executed now
    seconds: float = 0.0
    table: dict = field(default_factory=dict)  # status -> number of points in results.csv


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a study: both the same way (``sphlab study`` exits 128 + signum)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextmanager
def _stop_on_signals():
    """While a study runs, SIGINT and SIGTERM raise Interrupted in the main thread, once.

    Python's default for SIGTERM is to die on the spot, skipping the cleanup (kill the workers,
    remove what they were writing, write the table); and a second signal must not cut that
    cleanup short, so the first one ignores the next until the study is out. A signal that
    someone else handles or ignores (a shell ignores SIGINT in a background job) is left alone.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
    old = {sig: signal.getsignal(sig) for sig in defaults}
    ours = [sig for sig in defaults if old[sig] is defaults[sig]]

    def stop(signum, frame):
        for sig in ours:
            signal.signal(sig, signal.SIG_IGN)
        raise Interrupted(signum)

    for sig in ours:
        signal.signal(sig, stop)
    try:
        yield
    finally:
        for sig in ours:
            signal.signal(sig, old[sig])


def manifest_of(study, study_path, runs, cli_set, command: str) -> dict:
    return {
        "name": study.name, "description": study.description, "study_file": str(study_path),
        "command": command, "sphlab_version": __version__, "cli_set": list(cli_set),
        "spec": study.model_dump(mode="json", exclude_none=True),  # None: a figure left out
        "swept": sweep.swept_keys([r.point for r in runs]),
        "points": [{"id": r.id, "case": r.point.case, "values": r.point.values,
                    "config": r.config} for r in runs],
    }


class _Progress:
    """Counts by status and a bar over runs with the time left."""

    def __init__(self, name: str, total: int, show: bool):
        self.total, self.done = total, 0
        self.counts = {"ok": 0, "decoupled": 0, "unstable": 0, "failed": 0}
        self.bar = ProgressBar(f"study {name}") if show and total else None

    def __call__(self, job: Job, summary: dict) -> None:
        self.done += 1
        status = summary.get("status") or "failed"
        self.counts[status] = self.counts.get(status, 0) + 1
        if self.bar:
            c = self.counts
            self.bar.update(self.done / self.total, f"{self.done}/{self.total} runs: {c['ok']} ok, "
                                                    f"{c['failed']} failed, {c['unstable']} unstable, "
                                                    f"{c['decoupled']} decoupled")

    def close(self) -> None:
        if self.bar:
            self.bar.close(", ".join(f"{v} {k}" for k, v in self.counts.items()))


def _code_key(config: dict, prefix: str = "") -> tuple:
    """The config's words (plugin names and their options: what selects compiled code), not
    its numbers (which a compiled loop takes at run time)."""
    out = []
    for k, v in sorted(config.items()):
        if isinstance(v, dict):
            out += _code_key(v, f"{prefix}{k}.")
        elif isinstance(v, (str, bool)):
            out.append((f"{prefix}{k}", v))
    return tuple(out)


def _family(config: dict) -> tuple:
    """What most of a run's compiled code depends on: two runs of one scheme and kernel that
    differ in a wall model still share most of their loops."""
    return tuple(config.get(k, {}).get("name") for k in ("scheme", "kernel"))


def compile_first(jobs: list[Job]) -> list[Job]:
    """The jobs with the first of each code combination ahead of the rest, the firsts taken
    in turn from each scheme and kernel (longest first within each, the rest in study order):
    the workers then compile different code side by side, instead of two workers compiling
    the same loops at once, and the rest start from a warm cache."""
    seen, firsts, rest = set(), {}, []
    for job in jobs:
        key = _code_key(job.config)
        if key in seen:
            rest.append(job)
        else:
            firsts.setdefault(_family(job.config), []).append(job)
        seen.add(key)
    queues = [sorted(q, key=_steps, reverse=True) for q in firsts.values()]
    in_turn = [q[i] for i in range(max(map(len, queues), default=0)) for q in queues if i < len(q)]
    return in_turn + rest


def _steps(job: Job) -> float:
    """A run's time steps, t_end / dt, the scene's default duration where the config leaves
    it out (a guess where the scene sets it from nu): the longest run of a family starts
    first, so that it does not end the study alone (docs/decisions.md)."""
    t_end, dt = job.config.get("run", {}).get("t_end"), job.config.get("scheme", {}).get("dt")
    if not t_end:
        scene = registry("scene").entries.get(job.config.get("scene", {}).get("name"))
        t_end = getattr(scene.cls, "default_t_end", 0.0) if scene else 0.0
    return t_end / dt if t_end and dt else 0.0


def run_study(study_path, out=None, executor=None, workers=None, scheduler=None, cli_set=(),
              progress=True, command="", target=None, force=False, max_runs=None,
              cluster=None) -> Outcome:
    """Run what is missing of a study into ``out``; ``target`` replaces the function a worker
    calls per run (tests use it to plant faults in the workers).

    ``out`` must be new, empty, or this study's (by name: Store.claim); ``force`` runs it in a
    directory that holds another study's results (their runs stay, and are reused where the
    configs match; study.json, results.csv and report.md become this study's).
    Interrupted (SIGINT, SIGTERM), it keeps every finished run, discards those in flight,
    writes results.csv (not the report: that is for a finished study, or ``sphlab report``)
    and raises Interrupted.

    The local executor's workers start from a forkserver, which imports the calling script's
    main module again: a script that calls this needs the ``if __name__ == "__main__":`` guard.
    """
    t0 = time.perf_counter()
    study, runs = sweep.load(study_path, list(cli_set), max_runs)
    if workers is not None and workers < 1:
        raise UserError(f"--workers {workers}: needs at least 1")
    out = Path(out) if out else Path("results") / study.name
    store = Store(out)
    spec = load_cluster_spec(cluster) if cluster else (
        study.executor.cluster.model_dump(mode="json") if study.executor.cluster else None)
    ex = make_executor(executor or study.executor.name, workers or study.executor.workers,
                       scheduler or study.executor.scheduler, target or execute, spec)
    probe_writable(out)
    store.claim(study.name, force)  # before lock(), which would leave a .lock in a foreign directory
    # The executor first: a scheduler that cannot be reached, or workers that cannot see the
    # results directory, are found before anything is written.
    with ex.session(out), _stop_on_signals(), store.lock():
        store.claim(study.name, force)  # again with the lock: no other study can be writing now
        store.clean_stale()
        manifest = manifest_of(study, study_path, runs, cli_set, command)
        store.write_manifest(manifest)
        unique = {r.id: r for r in runs}
        jobs = compile_first([Job(rid, r.config, store.run_dir(rid)) for rid, r in unique.items()
                              if not store.is_complete(rid) or store.to_retry(rid)])
        for job in jobs:  # a run whose worker died: its failure is not its result
            if store.to_retry(job.id):
                store.discard(job.id)
        print(f"study {study.name}: {len(runs)} points, {len(unique)} runs, "
              f"{len(unique) - len(jobs)} done already, {len(jobs)} to run ({ex.describe()}); "
              f"results in {out}", file=sys.stderr)
        bar = _Progress(study.name, len(jobs), progress)
        stopped = None
        try:
            if jobs:
                ex.run(jobs, bar)
        except KeyboardInterrupt as exc:
            stopped = exc
            raise
        finally:
            bar.close()
            df = store.write_results(manifest)
            if stopped is None:
                from .report import write_report  # matplotlib: not before the checks are done

                write_report(store, manifest, df)
            else:
                done = sum(store.is_complete(rid) for rid in unique)
                print(f"study {study.name}: interrupted ({stopped or 'SIGINT'}): {done} of "
                      f"{len(unique)} runs done, kept in {out}; the same command resumes it",
                      file=sys.stderr)
                stopped.told = True  # for study_main: said already
    table = df["status"].value_counts().to_dict() if not df.empty else {}
    return Outcome(out, len(runs), len(unique), len(unique) - len(jobs), bar.counts,
                   time.perf_counter() - t0, table)


def rebuild_report(out) -> Path:
    store = Store(out)
    manifest = store.read_manifest()
    df = store.write_results(manifest)
    from .report import write_report

    return write_report(store, manifest, df)
