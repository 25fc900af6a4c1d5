"""Faults inside a run: each planted in a test-only plugin, each must end as a recorded result.

A plugin that raises makes the run 'failed', with its reason in metrics.json and the traceback
in DIR/traceback.txt (exit 1); a run that produces non-finite values is 'unstable' with the
reason (exit 0); the samples taken before the fault are kept. The test plugins are added to
the real registries (conftest's ``use_registries``), and the runs go through `sphlab run`.
"""

from __future__ import annotations

import io
import json
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pandas as pd
import pytest
import yaml

from sphlab.cli import main
from sphlab.orientation.fixed import FixedOrientation
from sphlab.registry import registries
from sphlab.scenes.rayleigh import Rayleigh

TINY = {
    "scene": {"name": "rayleigh", "length": 6.0, "height": 8.0},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 2,
               "correction": 1.6, "relax_steps": 2},
    "viscosity": {"name": "morris", "nu": 0.15},
    "run": {"t_end": 1.0, "sample_every": 0.25, "snapshots": 0, "figures": False},
}


class RaisingOrientation(FixedOrientation):
    """Raises from the second time step on (after relaxation and one good step)."""

    name = "raising_test"
    description = "test only: raises inside update"

    def update(self, state):
        if state.t > 0:
            raise RuntimeError(f"planted orientation fault at t = {state.t:g}")
        super().update(state)


class NaNRayleigh(Rayleigh):
    """Puts a NaN into one fluid particle's predicted velocity from t = 0.5 on."""

    name = "nan_rayleigh_test"

    def predictor(self, st, vx, vy, dt):
        if st.t >= 0.5:
            vx[3] = np.nan


class MeasureRaisingRayleigh(Rayleigh):
    name = "measure_raising_test"

    def measure(self, run):
        raise ZeroDivisionError("planted measure fault")


class BuildRaisingRayleigh(Rayleigh):
    name = "build_raising_test"

    def build(self, kernel, rng):
        raise ValueError("planted build fault")


class CheckRaisingRayleigh(Rayleigh):
    name = "check_raising_test"

    def check(self, plugins):
        raise KeyError("planted check fault")


@pytest.fixture
def planted(use_registries):
    real = registries()
    extra = {"orientation": [RaisingOrientation],
             "scene": [NaNRayleigh, MeasureRaisingRayleigh, BuildRaisingRayleigh,
                       CheckRaisingRayleigh]}
    use_registries({fam: [e.cls for e in reg.entries.values()] + extra.get(fam, [])
                    for fam, reg in real.items()})


def run(tmp_path, **sections):
    cfg = {**TINY, **sections}
    path = tmp_path / "fault.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    out = tmp_path / "out"
    err = io.StringIO()
    with redirect_stdout(io.StringIO()), redirect_stderr(err):
        rc = main(["run", str(path), "--out", str(out), "--no-progress"])
    return rc, out, err.getvalue()


def metrics(out):
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.usefixtures("planted")
def test_a_plugin_that_raises_is_a_failed_run_with_its_traceback(tmp_path):
    rc, out, err = run(tmp_path, orientation={"name": "raising_test"})
    assert rc == 1 and "Traceback" not in err
    m = metrics(out)
    assert m["status"] == "failed"
    assert m["status_reason"] == "RuntimeError: planted orientation fault at t = 0.25"
    tb = (out / "traceback.txt").read_text()
    assert tb.startswith("Traceback") and "in update" in tb and "planted orientation fault" in tb
    # What ran before the fault is kept: the t = 0 sample and the first step's.
    assert m["n_steps"] == 1
    prof = pd.read_csv(out / "profiles.csv")
    assert sorted(prof["t"].unique()) == [0.0, 0.25]
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["orientation"]["name"] == "raising_test"


@pytest.mark.usefixtures("planted")
def test_non_finite_values_end_the_run_as_unstable(tmp_path):
    rc, out, err = run(tmp_path, scene={"name": "nan_rayleigh_test", "length": 6.0, "height": 8.0})
    assert rc == 0 and "Traceback" not in err
    m = metrics(out)
    assert m["status"] == "unstable"
    # The NaN enters in the step from t = 0.5: the monitor stops the run at that step's end.
    assert m["status_reason"] == "non-finite velocity or position at step 3 (t = 0.75)"
    assert m["n_steps"] == 3
    assert not (out / "traceback.txt").exists()
    json.loads((out / "metrics.json").read_text(), parse_constant=pytest.fail)  # strict JSON
    prof = pd.read_csv(out / "profiles.csv")
    assert np.isfinite(prof["u"]).all() and sorted(prof["t"].unique()) == [0.0, 0.25, 0.5]


@pytest.mark.usefixtures("planted")
def test_a_scene_whose_measurement_raises_is_a_failed_run(tmp_path):
    rc, out, _ = run(tmp_path, scene={"name": "measure_raising_test", "length": 6.0, "height": 8.0})
    assert rc == 1
    m = metrics(out)
    assert m["status"] == "failed"
    assert m["status_reason"] == "measure: ZeroDivisionError: planted measure fault"
    assert m["n_steps"] == 4  # the simulation itself finished
    assert "planted measure fault" in (out / "traceback.txt").read_text()


@pytest.mark.usefixtures("planted")
def test_a_plugin_check_that_raises_is_a_plugin_error_not_a_traceback(tmp_path):
    rc, out, err = run(tmp_path, scene={"name": "check_raising_test", "length": 6.0, "height": 8.0})
    assert rc == 3 and "Traceback" not in err
    assert err.strip() == ("plugin error: scene 'check_raising_test': check() raised KeyError: "
                           "'planted check fault'")
    assert not out.exists()


@pytest.mark.usefixtures("planted")
def test_a_scene_whose_build_raises_is_a_failed_run(tmp_path):
    rc, out, _ = run(tmp_path, scene={"name": "build_raising_test", "length": 6.0, "height": 8.0})
    assert rc == 1
    assert metrics(out)["status"] == "failed"
    assert "planted build fault" in (out / "traceback.txt").read_text()
