"""Run a study: expand and validate, skip what is done, execute the rest, tabulate, report."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .. import __version__
from ..errors import UserError
from ..progress import ProgressBar
from . import sweep
from .executors import Job, execute, make_executor
from .report import write_report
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
        self.counts = {"ok": 0, "unstable": 0, "failed": 0}
        self.bar = ProgressBar(f"study {name}") if show and total else None

    def __call__(self, job: Job, summary: dict) -> None:
        self.done += 1
        status = summary.get("status") or "failed"
        self.counts[status] = self.counts.get(status, 0) + 1
        if self.bar:
            c = self.counts
            self.bar.update(self.done / self.total, f"{self.done}/{self.total} runs: {c['ok']} ok, "
                                                    f"{c['failed']} failed, {c['unstable']} unstable")

    def close(self) -> None:
        if self.bar:
            self.bar.close(", ".join(f"{v} {k}" for k, v in self.counts.items()))


def run_study(study_path, out=None, executor=None, workers=None, scheduler=None, cli_set=(),
              progress=True, command="", target=None) -> Outcome:
    """Run what is missing of a study into ``out``; ``target`` replaces the function a worker
    calls per run (tests use it to plant faults in the workers).

    The local executor's workers start from a forkserver, which imports the calling script's
    main module again: a script that calls this needs the ``if __name__ == "__main__":`` guard.
    """
    t0 = time.perf_counter()
    study, runs = sweep.load(study_path, list(cli_set))
    if workers is not None and workers < 1:
        raise UserError(f"--workers {workers}: needs at least 1")
    out = Path(out) if out else Path("results") / study.name
    store = Store(out)
    ex = make_executor(executor or study.executor.name, workers or study.executor.workers,
                       scheduler or study.executor.scheduler, target or execute)
    with store.lock():
        store.clean_stale()
        manifest = manifest_of(study, study_path, runs, cli_set, command)
        store.write_manifest(manifest)
        unique = {r.id: r for r in runs}
        jobs = [Job(rid, r.config, store.run_dir(rid)) for rid, r in unique.items()
                if not store.is_complete(rid)]
        print(f"study {study.name}: {len(runs)} points, {len(unique)} runs, "
              f"{len(unique) - len(jobs)} done already, {len(jobs)} to run ({ex.describe()}); "
              f"results in {out}", file=sys.stderr)
        bar = _Progress(study.name, len(jobs), progress)
        try:
            if jobs:
                ex.run(jobs, bar)
        finally:
            bar.close()
            df = store.write_results(manifest)
            write_report(store, manifest, df)
    table = df["status"].value_counts().to_dict() if not df.empty else {}
    return Outcome(out, len(runs), len(unique), len(unique) - len(jobs), bar.counts,
                   time.perf_counter() - t0, table)


def rebuild_report(out) -> Path:
    store = Store(out)
    manifest = store.read_manifest()
    df = store.write_results(manifest)
    return write_report(store, manifest, df)
