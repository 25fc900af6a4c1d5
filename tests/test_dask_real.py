"""The dask executor against real processes (issue 17): a `dask scheduler` and a `dask worker`
started from another working directory, killed by PID at the end; a worker that does not share
the results directory (its own mount namespace); `sphlab study` as a subprocess, stopped by a
real SIGTERM; cluster specs built into the cluster objects they describe.

The runs are tiny Rayleigh channels (about 60 particles, a few steps).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from sphlab.run import MACHINE_KEYS

pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SPHLAB = BIN / "sphlab"
TINY = {"scene.length": 6, "scene.height": 10, "run.t_end": 2, "scheme.relax_steps": 5,
        "run.snapshots": 0, "run.figures": False, "scene.fit_from": 0.5, "run.sample_every": 0.5}
# what differs between any two processes by design: the clock, and the command line that
# ran the run (a local worker records the study's, a dask worker its own)
TIMING = (*MACHINE_KEYS, "command")


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


def _scheduler_address(file: Path, wait: float = 60.0) -> str:
    """The address a starting scheduler writes to its scheduler file. dask writes the file in
    place, so it can exist and still be empty or partial: read until it parses."""
    deadline = time.time() + wait
    while time.time() < deadline:
        try:
            return json.loads(file.read_text())["address"]
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            time.sleep(0.1)
    raise AssertionError(f"the dask scheduler wrote no address to {file} within {wait:g} s")


def start_cluster(where: Path, prefix: list[str] = ()) -> tuple[str, list]:
    """A scheduler and one single-threaded worker, both started in ``where``; (address, procs)."""
    where.mkdir(parents=True, exist_ok=True)
    file = where / "scheduler.json"
    log = open(where / "dask.log", "ab")
    sched = subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                              "0", "--no-dashboard", "--scheduler-file", str(file)],
                             cwd=where, stdout=log, stderr=log)
    procs = [sched]
    address = _scheduler_address(file)
    worker = subprocess.Popen([*prefix, str(BIN / "dask"), "worker", address, "--nworkers", "1",
                               "--nthreads", "1", "--no-dashboard"],
                              cwd=where, stdout=log, stderr=log)
    procs.append(worker)
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(1, timeout=60)
    return address, procs


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    address, procs = start_cluster(tmp_path_factory.mktemp("elsewhere"))
    yield address
    for proc in reversed(procs):
        _stop(proc)


def write_study(where: Path, body: str = "", name: str = "d") -> Path:
    path = where / f"{name}.yaml"
    path.write_text(f"name: {name}\nbase: {ROOT}/configs/rayleigh.yaml\nfigures: {{}}\n"
                    f"set: {json.dumps(TINY)}\n" + textwrap.dedent(body))
    return path


def sphlab(*args, cwd, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(SPHLAB), *map(str, args), "--no-progress"], cwd=cwd,
                          capture_output=True, text=True, timeout=300, **kw)


def run_files(out: Path) -> dict:
    """run id -> (metrics without timings, every csv's bytes)."""
    files = {}
    for run in sorted((out / "runs").iterdir()):
        metrics = json.loads((run / "metrics.json").read_text())
        files[run.name] = ({k: v for k, v in metrics.items() if k not in TIMING},
                           {p.name: p.read_bytes() for p in sorted(run.rglob("*.csv"))})
    return files


def test_a_relative_out_with_workers_elsewhere_gives_the_local_executors_results(
        scheduler, tmp_path):
    here = tmp_path / "client"
    here.mkdir()
    study = write_study(here, "grid: {scheme.iterations: [1, 4]}\nseeds: [0, 1]\n")
    proc = sphlab("study", study.name, "--executor", "dask", "--scheduler", scheduler,
                  "--out", "results/q", cwd=here)
    assert proc.returncode == 0, proc.stderr
    df = pd.read_csv(here / "results/q/results.csv")
    assert len(df) == 4 and set(df["status"]) == {"ok"}, df[["status", "reason"]]
    assert not list(here.parent.glob("elsewhere*/results"))  # nothing in the workers' cwd
    assert sphlab("study", study.name, "--out", "results/local", cwd=here).returncode == 0
    dask_runs, local_runs = run_files(here / "results/q"), run_files(here / "results/local")
    assert dask_runs and dask_runs == local_runs


def test_an_unreachable_scheduler_is_reported_before_anything_is_written(tmp_path, monkeypatch,
                                                                        capsys):
    from sphlab.cli import main
    from sphlab.study.executors import DaskExecutor

    monkeypatch.setattr(DaskExecutor, "connect_timeout", "1s")
    study = write_study(tmp_path)
    out = tmp_path / "new"
    assert main(["study", str(study), "--executor", "dask", "--scheduler", "tcp://127.0.0.1:9",
                 "--out", str(out), "--no-progress"]) == 2
    assert "cannot reach the dask scheduler" in capsys.readouterr().err
    assert not out.exists()


def test_sigterm_cancels_the_runs_and_none_publishes_after_the_study_left(scheduler, tmp_path):
    # one long run first (16000 steps, a few seconds), short ones queued behind it
    study = write_study(tmp_path, """
        cases:
          - name: long
            set: {run.t_end: 4000, run.sample_every: 1000}
          - name: short
            seeds: [0, 1, 2]
    """)
    out = tmp_path / "out"
    proc = subprocess.Popen([str(SPHLAB), "study", str(study), "--executor", "dask",
                             "--scheduler", scheduler, "--out", str(out), "--no-progress"],
                            stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    deadline = time.time() + 120
    while not list((out / "runs").glob(".*.tmp-*")) and time.time() < deadline:
        time.sleep(0.05)
    in_flight = list((out / "runs").glob(".*.tmp-*"))
    assert in_flight, "no run started"
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM and "Traceback" not in err, err
    assert list((out / "runs").glob(".stop-*")), "no stop flag for the tasks on the workers"
    # the task in flight ends on the worker (dask cannot stop it): it publishes nothing
    deadline = time.time() + 120
    while any(p.exists() for p in in_flight) and time.time() < deadline:
        time.sleep(0.1)
    assert not any(p.exists() for p in in_flight), "the task in flight never ended"
    assert not list((out / "runs").glob("*/metrics.json")), "a task published after the stop"
    # the lock is free again: the same command resumes
    again = sphlab("study", study, "--executor", "dask", "--scheduler", scheduler, "--out", out,
                   cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert set(pd.read_csv(out / "results.csv")["status"]) == {"ok"}


@pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("unshare"),
                    reason="needs root and unshare for a mount namespace")
def test_workers_that_do_not_share_the_results_directory_are_found_up_front(tmp_path):
    here = tmp_path / "client"
    here.mkdir()
    # the worker sees an empty tmpfs where this process sees `client`: another filesystem
    hide = ["unshare", "--mount", "--propagation", "private", "sh", "-c",
            f'mount -t tmpfs none {here} && exec "$@"', "sh"]
    address, procs = start_cluster(tmp_path / "elsewhere", prefix=hide)
    try:
        study = write_study(tmp_path)
        proc = sphlab("study", study, "--executor", "dask", "--scheduler", address, "--out",
                      here / "results", cwd=tmp_path)
    finally:
        for p in reversed(procs):
            _stop(p)
    assert proc.returncode == 2, proc.stderr
    assert "the workers need the results directory on a filesystem they share" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert list(here.iterdir()) == []


# ---------------------------------------------------------------------------------------------
# cluster specs


def test_a_slurm_spec_builds_the_job_script_it_would_submit(tmp_path):
    pytest.importorskip("dask_jobqueue")
    from sphlab.study.cluster import job_script, load_cluster_spec

    path = tmp_path / "slurm.yaml"
    path.write_text("kind: slurm\njobs: 4\noptions:\n  memory: 4GB\n  walltime: '02:00:00'\n"
                    "  account: proj\n  job_extra_directives: ['--partition=short']\n")
    script = job_script(load_cluster_spec(path))
    for line in ("#SBATCH -A proj", "#SBATCH --mem=4G", "#SBATCH -t 02:00:00",
                 "#SBATCH --partition=short", "#SBATCH --cpus-per-task=1"):
        assert line in script.splitlines(), script
    assert "--nthreads 1" in script  # one run per worker process


@pytest.mark.parametrize("text, expect", [
    ("kind: slurmm\n", "spec.yaml:1: kind: Input should be 'local', 'slurm'"),
    ("kind: slurm\njobs: true\n", "spec.yaml:2: jobs: Input should be a valid integer"),
    ("kind: slurm\noptions: {walltme: 1}\n", "options for slurm:"),
])
def test_a_bad_cluster_spec_is_one_error_line(tmp_path, text, expect):
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    study = write_study(tmp_path)
    proc = sphlab("study", study, "--executor", "dask", "--cluster", path, "--out", "o",
                  cwd=tmp_path)
    assert proc.returncode == 2 and expect in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_a_local_cluster_spec_runs_a_study(tmp_path):
    spec = tmp_path / "local.yaml"
    spec.write_text("kind: local\njobs: 1\n")
    study = write_study(tmp_path, "seeds: [0, 1]\n")
    proc = sphlab("study", study, "--executor", "dask", "--cluster", spec, "--out", "o",
                  cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "a local cluster from the cluster spec" in proc.stderr
    assert set(pd.read_csv(tmp_path / "o/results.csv")["status"]) == {"ok"}


def _die(config, run_dir):
    """A task that kills the dask worker process running it (its nanny starts another)."""
    os._exit(1)


def test_a_run_whose_dask_worker_died_is_retried_at_the_next_start(tmp_path):
    import cloudpickle
    import dask

    from sphlab.study.runner import run_study

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import tests
    study = write_study(tmp_path)
    out = tmp_path / "out"
    # dask gives up on a task at once (KilledWorker) instead of after 3 deaths
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        res = run_study(study, out, executor="dask", workers=1, progress=False, target=_die)
    assert res.counts["failed"] == 1
    df = pd.read_csv(out / "results.csv")
    run_dir = out / "runs" / df.loc[0, "run_id"]
    assert "dask workers running it died" in df.loc[0, "reason"]
    assert str(run_dir.absolute()) in df.loc[0, "reason"]
    assert json.loads((run_dir / "metrics.json").read_text())["retry"] is True
    again = run_study(study, out, executor="dask", workers=1, progress=False)
    assert again.already == 0 and again.counts["ok"] == 1
    assert set(pd.read_csv(out / "results.csv")["status"]) == {"ok"}


def test_a_scheduler_without_workers_is_reported_before_anything_is_written(tmp_path, monkeypatch,
                                                                           capsys):
    from sphlab.cli import main
    from sphlab.study.executors import DaskExecutor

    file = tmp_path / "scheduler.json"
    sched = subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                              "0", "--no-dashboard", "--scheduler-file", str(file)],
                             cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        address = _scheduler_address(file)
        monkeypatch.setattr(DaskExecutor, "probe_timeout", 2.0)
        out = tmp_path / "out"
        assert main(["study", str(write_study(tmp_path)), "--executor", "dask", "--scheduler",
                     address, "--out", str(out), "--no-progress"]) == 2
    finally:
        _stop(sched)
    assert "no dask worker ran a task within 2 s" in capsys.readouterr().err
    assert not out.exists()
