"""Determinism: the same config and seed give the same bits, run after run, in and out of process.

Compared exactly (no tolerance): metrics.json without its timing keys, profiles.csv,
timeseries.csv and the particle snapshot. Two configs: the circular M4 kernel, and the
elliptic kernel with the mean-flow orientation, whose per-particle tensors and neighbourhood
averages add parallel loops of their own. docs/determinism.md says what more threads change;
tests/test_timing.py compares a cold and a warm compile cache.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numba
import numpy as np
import pytest
import yaml

from sphlab.cli import main
from sphlab.run import MACHINE_KEYS

TIMING = {*MACHINE_KEYS, "command"}  # the run's record of how it was started, which differs here by design

BASE = {
    # fit_from = 1: the erfc fit (nu_eff) uses this short run's samples too
    "scene": {"name": "rayleigh", "length": 8.0, "height": 12.0, "fit_from": 1.0},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 3,
               "correction": 1.6, "relax_steps": 10},
    "viscosity": {"name": "morris", "nu": 0.15},
    # max_noise: a 12-spacing-high channel's binned profile is noisy; the comparison wants the
    # whole run, not the monitor's verdict on it
    "run": {"t_end": 5.0, "sample_every": 1.0, "snapshots": 1, "figures": False,
            "monitor": {"max_noise": 0.2}},
    "seed": 7,
}
CASES = {
    "m4": {"kernel": {"name": "m4"}},
    # f = 0.3: at the paper's 0.6 this tiny channel turns noisy within a few steps
    "elliptic-mean_flow": {"kernel": {"name": "elliptic", "f": 0.3},
                           "viscosity": {"name": "transformed", "nu": 0.15},
                           "orientation": {"name": "mean_flow"}},
}


@pytest.fixture(params=sorted(CASES))
def config(request, tmp_path) -> Path:
    path = tmp_path / f"{request.param}.yaml"
    path.write_text(yaml.safe_dump({**BASE, **CASES[request.param]}, sort_keys=False))
    return path


def run_in_process(config: Path, out: Path, *sets: str) -> Path:
    args = ["run", str(config), "--out", str(out), "--no-progress"]
    with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
        assert main(args + [a for s in sets for a in ("--set", s)]) == 0
    return out


def outputs(out: Path) -> dict:
    """Everything a run wrote that must not change, in comparable form."""
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok", metrics
    (snap,) = sorted((out / "snapshots").glob("*.npz"))
    with np.load(snap) as z:
        arrays = {k: z[k].tobytes() for k in z.files}
    return {"metrics": {k: v for k, v in metrics.items() if k not in TIMING},
            "profiles.csv": (out / "profiles.csv").read_bytes(),
            "timeseries.csv": (out / "timeseries.csv").read_bytes(),
            "snapshot": arrays}


def assert_identical(a: dict, b: dict) -> None:
    assert a["metrics"] == b["metrics"]
    for key in ("profiles.csv", "timeseries.csv"):
        assert a[key] == b[key], f"{key} differs"
    assert a["snapshot"].keys() == b["snapshot"].keys()
    for k in a["snapshot"]:
        assert a["snapshot"][k] == b["snapshot"][k], f"snapshot array {k} differs"


def test_same_config_same_bits_in_process_and_in_a_subprocess(config, tmp_path):
    first = outputs(run_in_process(config, tmp_path / "a"))
    assert_identical(first, outputs(run_in_process(config, tmp_path / "b")))
    env = {**os.environ, "PYTHONHASHSEED": "12345"}  # nothing may depend on str hashing either
    proc = subprocess.run([sys.executable, "-m", "sphlab.cli", "run", str(config), "--out",
                           str(tmp_path / "c"), "--no-progress"], capture_output=True, text=True,
                          env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert_identical(first, outputs(tmp_path / "c"))


def test_another_seed_changes_the_result(config, tmp_path):
    """The comparison above is not vacuous: the seed (the lattice jitter) reaches the output."""
    a = outputs(run_in_process(config, tmp_path / "a"))
    b = outputs(run_in_process(config, tmp_path / "b", "seed=8"))
    assert a["profiles.csv"] != b["profiles.csv"]
    assert a["metrics"]["nu_eff"] != b["metrics"]["nu_eff"]


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread here")
def test_two_threads_give_the_same_bits(config, tmp_path):
    """Every parallel loop gathers each particle's sum in its own row (no reductions across
    threads), so the thread count changes the schedule, not the arithmetic."""
    before = numba.get_num_threads()
    try:
        one = outputs(run_in_process(config, tmp_path / "one", "run.threads=1"))
        two = outputs(run_in_process(config, tmp_path / "two", "run.threads=2"))
        assert numba.get_num_threads() == 2  # the run did use two threads
    finally:
        numba.set_num_threads(before)
    assert_identical(one, two)
