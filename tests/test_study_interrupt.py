"""Stopping a study for real (SIGINT, SIGTERM to a `sphlab study` subprocess) and resuming it,
and a results directory that belongs to another study.

The runs are tiny Rayleigh flows (60 fluid particles): five short ones (8 steps) and one long
one (12000 steps, about 2 s), which is the first job, so that when the signal comes some runs
are done, the long one is in flight on one worker and short ones go on on the other.
Independent checks: the run directories and metrics files on disk (counts, mtimes, contents)
and the process table in /proc (no process of the study outlives it).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from sphlab import config
from sphlab.cli import main
from sphlab.study.runner import run_study
from sphlab.study.store import TMP_MARK

ROOT = Path(__file__).resolve().parents[1]
TINY = {"scene.length": 6, "scene.height": 10, "run.t_end": 2, "scheme.relax_steps": 5,
        "run.snapshots": 0, "run.figures": False, "scene.fit_from": 0.5, "run.sample_every": 0.5}
LONG = {"run.t_end": 3000, "run.sample_every": 500}  # 12000 steps of dt = 0.25
LONG_STEPS = 12000
on_linux = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")


@pytest.fixture(scope="module", autouse=True)
def warm():
    """Compile once here, so that the study's workers load the loops from numba's cache."""
    from sphlab.run import simulate

    simulate(config.load_config(ROOT / "configs/rayleigh.yaml",
                                [f"{k}={v}" for k, v in TINY.items()]))


def write_study(tmp_path, body: str, name="t") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"name: {name}\nbase: {ROOT}/configs/rayleigh.yaml\nfigures: {{}}\n"
                    f"set: {json.dumps(TINY)}\n" + textwrap.dedent(body))
    return path


def metrics_files(out: Path) -> dict:
    """run id -> (mtime in ns, bytes) of every published metrics.json. pathlib's glob also
    matches the hidden directories of runs in flight, which a worker renames away at any
    moment: they are not published, and reading one would race with that rename."""
    return {p.parent.name: (p.stat().st_mtime_ns, p.read_bytes())
            for p in (out / "runs").glob("*/metrics.json") if not p.parent.name.startswith(".")}


def partial_dirs(out: Path) -> list:
    return sorted(p.name for p in (out / "runs").glob(f".*{TMP_MARK}*"))


def _stat(pid: int) -> list[str] | None:
    try:  # the fields after "(comm)": state, ppid, ...
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def descendants(pid: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        fields = _stat(int(entry.name)) if entry.name.isdigit() else None
        if fields:
            children.setdefault(int(fields[1]), []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        kids = children.get(todo.pop(), [])
        out += kids
        todo += kids
    return out


def alive(pids: list[int]) -> list[int]:
    return [p for p in pids if (f := _stat(p)) is not None and f[0] != "Z"]


def _start(study: Path, out: Path) -> subprocess.Popen:
    """`sphlab study` in its own process group (a terminal's Ctrl-C signals the whole group),
    with SIGINT at its default even when this test runs as a background job (which ignores it)."""
    def child():
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    return subprocess.Popen([sys.executable, "-m", "sphlab.cli", "study", str(study), "--out",
                             str(out), "--workers", "2", "--no-progress"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=child)


def _wait_mid_way(proc, out: Path) -> str:
    """Until a short run is done while the long one is in flight; returns the long run's id."""
    deadline = time.time() + 90
    long_id = None
    while time.time() < deadline and proc.poll() is None:
        if long_id is None and (out / "study.json").exists():
            points = json.loads((out / "study.json").read_text())["points"]
            long_id = next(p["id"] for p in points if p["case"] == "long")
        done = metrics_files(out)
        if long_id and done and long_id not in done and \
                list((out / "runs").glob(f".{long_id}{TMP_MARK}*")):
            return long_id
        time.sleep(0.005)
    proc.kill()
    pytest.fail(f"the study never got mid-way: {proc.communicate()[1][-2000:]}")


@on_linux
@pytest.mark.parametrize("sig, how", [
    (signal.SIGINT, "group"),     # Ctrl-C in a terminal: the study and its workers at once
    (signal.SIGINT, "study"),     # kill -INT PID: the workers hear nothing, the study stops them
    (signal.SIGTERM, "study"),    # kill PID, timeout(1)
    (signal.SIGTERM, "each"),     # a batch system's stop, to every process, the workers first
], ids=["ctrl-c", "sigint", "sigterm", "sigterm-each"])
def test_a_signalled_study_stops_at_once_and_resumes_losing_and_repeating_nothing(
        tmp_path, sig, how):
    study = write_study(tmp_path, f"""
        cases:
          - name: long
            set: {json.dumps(LONG)}
          - name: short
            seeds: [0, 1, 2, 3, 4]
    """)
    out = tmp_path / "out"
    proc = _start(study, out)
    long_id = _wait_mid_way(proc, out)
    family = descendants(proc.pid)
    assert len(alive(family)) >= 3, "expected a forkserver and two workers"
    if how == "each":
        for pid in reversed(family):  # the workers first, then the forkserver
            os.kill(pid, sig)
        time.sleep(0.3)  # time for a worker to die of it, were it to
    t0 = time.monotonic()
    os.killpg(proc.pid, sig) if how == "group" else os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    stopped_in = time.monotonic() - t0

    # stopped promptly, with the conventional code, a message and no traceback
    assert proc.returncode == 128 + sig, err
    assert "interrupted" in err and "Traceback" not in err, err
    assert "leaked semaphore" not in err, err  # numba's lock in each killed worker (issue 17)
    assert stopped_in < 10.0, stopped_in
    print(f"{sig.name}: stopped in {stopped_in:.2f} s")
    # the long run was stopped, not waited for, and no process of the study outlives it
    deadline = time.time() + 5
    while alive(family) and time.time() < deadline:
        time.sleep(0.05)
    assert not alive(family), "a worker outlived the interrupted study"
    done = metrics_files(out)
    assert long_id not in done, "the run in flight was recorded as a result (or finished)"
    assert 1 <= len(done) <= 5
    assert partial_dirs(out) == [], "the runs in flight were left half-written"
    df = pd.read_csv(out / "results.csv")
    assert (df["status"] == "ok").sum() == len(done) and len(df) == 6
    assert set(df["status"]) <= {"ok", "missing"}, "an interrupted run was recorded as a result"
    time.sleep(0.5)
    assert metrics_files(out) == done

    # a half-written run never counts as done, even one that got as far as its metrics.json
    stub = out / "runs" / f".{long_id}{TMP_MARK}elsewhere-1"
    stub.mkdir()
    (stub / "metrics.json").write_text(json.dumps({"status": "ok", "n_steps": 1}))
    res = run_study(study, out, workers=2, progress=False)
    assert res.already == len(done)
    assert res.counts == {"ok": 6 - len(done), "decoupled": 0, "unstable": 0, "failed": 0}
    after = metrics_files(out)
    assert len(after) == 6 and all(after[k] == v for k, v in done.items())
    assert json.loads(after[long_id][1])["n_steps"] == LONG_STEPS  # a real run, not the stub
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(after)
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 6 and df["run_id"].is_unique and set(df["status"]) == {"ok"}


@pytest.mark.parametrize("plant, message", [
    ({"study.json": json.dumps({"name": "other", "points": []})},
     "holds the results of another study, 'other' (its study.json)"),
    ({"study.json": "{not json"}, "holds a study.json that cannot be read"),
    ({"config.yaml": "scene: {}\n", "metrics.json": "{}"}, "holds a single run's results (config.yaml), not a study's"),
    ({"notes.txt": "mine"}, "is not empty and holds no study (no study.json)"),
])
def test_a_directory_that_is_not_this_studys_is_refused_and_left_untouched(
        tmp_path, capsys, plant, message):
    out = tmp_path / "out"
    out.mkdir()
    for name, text in plant.items():
        (out / name).write_text(text)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["study", str(write_study(tmp_path, "seeds: [0]\n")), "--out", str(out),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"error: {out}: {message}; choose another directory, "
                   f"or pass --force to run study 't' there"), err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_same_name_resumes_and_extends_another_name_is_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "out"

    def study(name, body):
        return ["study", str(write_study(tmp_path, body, name)), "--out", str(out),
                "--workers", "1", "--no-progress"]

    assert main(study("a", "seeds: [0]\n")) == 0
    first = metrics_files(out)
    assert len(first) == 1

    capsys.readouterr()
    assert main(study("b", "seeds: [7]\n")) == 2
    assert capsys.readouterr().err.strip().startswith(
        f"error: {out}: holds the results of another study, 'a'")
    assert json.loads((out / "study.json").read_text())["name"] == "a"
    assert metrics_files(out) == first

    # the same study with one more case: its finished run is reused, not run again
    assert main(study("a", "cases:\n  - {name: one, seeds: [0]}\n  - {name: two, seeds: [1]}\n")) == 0
    assert "2 runs (1 done already; now 1 ok" in capsys.readouterr().out
    extended = metrics_files(out)
    assert len(extended) == 2 and all(extended[k] == v for k, v in first.items())

    assert main(study("b", "seeds: [7]\n") + ["--force"]) == 0
    assert json.loads((out / "study.json").read_text())["name"] == "b"
    df = pd.read_csv(out / "results.csv")
    assert list(df["seed"]) == [7] and list(df["status"]) == ["ok"]
    forced = metrics_files(out)
    assert len(forced) == 3 and all(forced[k] == v for k, v in extended.items())
