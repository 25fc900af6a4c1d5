"""Every key a run writes to metrics.json is explained in docs/metrics.md; run metadata is recorded."""

from __future__ import annotations

import json
import platform
import re
import sys
from pathlib import Path

import numba
import pandas as pd
import pytest
import yaml

import sphlab
from sphlab.cli import main

DOCS = Path(__file__).resolve().parents[1] / "docs"
RAYLEIGH = {
    "scene": {"name": "rayleigh", "length": 8.0, "height": 8.0, "fit_from": 0.5},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 2,
               "correction": 1.6, "relax_steps": 2},
    "viscosity": {"name": "morris", "nu": 0.15},
    "run": {"t_end": 1.5, "sample_every": 0.25, "snapshots": 0, "figures": False},
}


def glossary() -> set[str]:
    """The names in the first column of docs/metrics.md's tables."""
    names = set()
    for line in (DOCS / "metrics.md").read_text().splitlines():
        if line.startswith("| `"):
            names.update(re.findall(r"`([A-Za-z0-9_]+)`", line.split("|")[1]))
    return names


@pytest.fixture(scope="module")
def rayleigh_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("gloss")
    (tmp / "c.yaml").write_text(yaml.safe_dump(RAYLEIGH))
    assert main(["run", str(tmp / "c.yaml"), "--out", str(tmp / "out"), "--no-progress"]) == 0
    return tmp / "out"


def test_every_key_of_a_run_is_in_the_glossary(rayleigh_run):
    keys = set(json.loads((rayleigh_run / "metrics.json").read_text()))
    assert {"nu_eff_ratio", "psi6_final", "command"} <= keys  # the run measured something
    assert keys - glossary() == set()


def test_every_metric_of_the_shipped_studies_is_in_the_glossary():
    """results.csv of every study in docs/: runs of every scene and scheme (their config
    columns, scene.*, kernel.*, ..., and the table's own columns are no metrics)."""
    cols = set()
    for csv in DOCS.glob("*/results.csv"):
        cols |= set(pd.read_csv(csv, nrows=1).columns)
    metrics = {c for c in cols if "." not in c} - {"run_id", "case", "reason", "seed"}
    assert len(metrics) > 40
    assert metrics - glossary() == set()


def test_a_run_records_what_made_it(rayleigh_run):
    m = json.loads((rayleigh_run / "metrics.json").read_text())
    assert m["sphlab_version"] == sphlab.__version__
    assert m["python_version"] == platform.python_version()
    assert m["numba_version"] == numba.__version__
    assert m["platform"] == platform.platform()
    # pytest, or an xdist worker's interpreter started with -c
    assert "pytest" in m["command"] or "sphlab" in m["command"] or \
        m["command"].startswith(f"{Path(sys.executable).name} -c"), m["command"]
    text = (rayleigh_run / "config.yaml").read_text()
    assert f"# sphlab_version: {sphlab.__version__}\n" in text
    assert f"# numba_version: {numba.__version__}\n" in text
    assert yaml.safe_load(text)["scene"]["name"] == "rayleigh"  # the comments change nothing


def test_angular_momentum_drift_is_absent_for_a_flow_that_starts_at_rest(rayleigh_run):
    m = json.loads((rayleigh_run / "metrics.json").read_text())
    assert "angular_momentum_rel_drift" not in m  # L(0) = 0: a relative drift means nothing
    assert "angular_momentum_rel_drift" in glossary()
