"""The example distribution examples/sphlab-plate (a scene with a moving wall and a wall model
with a parameter), installed with pip as CI does: listed with its parameters, used by a study
from YAML beside sphlab's own plugins, and passing its own tests. Skipped where it is not
installed (`pip install -e examples/sphlab-plate`; .ci/run installs every examples/*/).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from tests.example_packages import assert_own_tests_pass, cli, installed

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sphlab-plate"

DIST, pytestmark = installed("sphlab-plate")


def test_plugins_lists_the_wall_model_with_its_parameter():
    rc, out, _ = cli("plugins", "--json")
    assert rc == 0
    listing = json.loads(out)
    wall = listing["wall_model"]["partial_slip"]
    assert wall["origin"].startswith("sphlab-plate 0.1.0")
    keep = [p for p in wall["params"] if p["key"] == "keep"]
    assert keep and keep[0]["default"] == 0.5
    assert "stopped_plate" in listing["scene"]


def test_its_own_tests_pass():
    """The package's tests (sphlab.testing.check_wall_model, the exact solution), as its
    author runs them."""
    assert_own_tests_pass(EXAMPLE)


def test_its_study_runs_from_yaml(tmp_path):
    """The distribution's study, shortened: both of its plugins beside sphlab's walls."""
    out = tmp_path / "out"
    rc, _, err = cli("study", EXAMPLE / "studies" / "stopped_plate.yaml", "--out", out,
                     "--workers", 1, "--no-progress", "--set", "scene.height=12",
                     "--set", "scene.t_stop=8", "--set", "scene.fit_from=4",
                     "--set", "run.t_end=12", "--set", "run.sample_every=4",
                     "--set", "scheme.relax_steps=10")
    assert rc == 0, err
    table = pd.read_csv(out / "results.csv")
    assert sorted(set(table["wall_model.name"])) == ["full", "normal_only", "partial_slip"]
    assert set(table["status"]) == {"ok"}
    assert table["nu_eff_ratio"].notna().all()
