"""The results store (hashing, completeness, the table), the Pareto front and the markdown table.

References: the hash is recomputed from its definition (sha256 of canonical JSON) and in a fresh
interpreter; the Pareto front against the O(n^2) definition of dominance; the markdown table
against text written out by hand.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sphlab import __version__
from sphlab.config import load_config, to_dict
from sphlab.study.executors import publish, write_failure
from sphlab.study.figures import pareto_front
from sphlab.study.frame import markdown_table
from sphlab.study.store import Store, code_versions, lookup, run_id

ROOT = Path(__file__).resolve().parents[1]


def config(*overrides):
    return to_dict(load_config(ROOT / "configs/rayleigh.yaml", list(overrides)))


def test_run_id_is_sha256_of_canonical_config_version_and_code():
    cfg = config()
    code = code_versions(cfg)
    assert set(code) == {"sphlab"} and code["sphlab"].startswith(__version__ + " ")
    blob = json.dumps({"config": cfg, "sphlab": __version__, "code": code}, sort_keys=True,
                      separators=(",", ":"))
    assert run_id(cfg) == hashlib.sha256(blob.encode()).hexdigest()[:16]


def test_run_id_is_stable_across_key_order_and_processes():
    cfg = config()
    shuffled = {k: cfg[k] for k in reversed(list(cfg))}
    assert run_id(shuffled) == run_id(cfg)
    code = ("from sphlab.config import load_config, to_dict; from sphlab.study.store import run_id;"
            f"print(run_id(to_dict(load_config({str(ROOT / 'configs/rayleigh.yaml')!r}))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == run_id(cfg)


@pytest.mark.parametrize("change", ["kernel.h=1.0000001", "seed=1", "run.t_end=250.5",
                                    "scheme.iterations=5", "wall_model.name=full",
                                    "run.monitor.max_speed=6"])
def test_run_id_changes_with_any_config_change(change):
    assert run_id(config(change)) != run_id(config())


def test_run_id_changes_with_the_version_and_not_with_equal_spellings():
    cfg = config()
    assert run_id(cfg, "0.1.0") != run_id(cfg, "0.1.1")
    # the resolved config is what is hashed: 2 and 2.0, an omitted default and an explicit one
    assert run_id(config("scheme.bound_fraction=1")) == run_id(config("scheme.bound_fraction=1.0"))
    assert run_id(config("kernel.h=1")) == run_id(config())


def test_a_run_is_complete_only_once_published(tmp_path):
    store = Store(tmp_path)
    final = store.run_dir("abc")
    tmp = tmp_path / "runs" / ".abc.tmp-x"
    tmp.mkdir(parents=True)
    (tmp / "metrics.json").write_text("{}")
    assert not store.is_complete("abc")
    assert publish(tmp, final) and store.is_complete("abc")
    # a second writer that finishes later does not replace the first
    tmp2 = tmp_path / "runs" / ".abc.tmp-y"
    tmp2.mkdir()
    (tmp2 / "metrics.json").write_text('{"late": 1}')
    assert not publish(tmp2, final) and not tmp2.exists()
    assert json.loads((final / "metrics.json").read_text()) == {}


def test_interrupted_leftovers_are_replaced_and_stale_temporaries_cleaned(tmp_path):
    store = Store(tmp_path)
    final = store.run_dir("abc")
    final.mkdir(parents=True)
    (final / "profiles.csv").write_text("half")  # interrupted: files but no metrics.json
    metrics = write_failure(final, {"a": 1}, "boom")
    assert metrics["status"] == "failed" and store.is_complete("abc")
    assert not (final / "profiles.csv").exists()
    (tmp_path / "runs" / ".def.tmp-host-1").mkdir()
    assert store.clean_stale() == 1
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["abc"]


def test_results_rows_take_swept_values_from_the_resolved_config(tmp_path):
    store = Store(tmp_path)
    cfg = config("kernel.h=1.5")
    manifest = {"swept": ["kernel.h", "kernel", "seed"], "points": [
        {"id": "r1", "case": "c", "values": {}, "config": cfg}]}
    final = store.run_dir("r1")
    final.mkdir(parents=True)
    (final / "metrics.json").write_text(json.dumps(
        {"status": "unstable", "status_reason": "why", "nu_eff_ratio": 1.2, "warnings": ["a", "b"]}))
    (row,) = store.results_frame(manifest).to_dict("records")
    assert row["kernel.h"] == 1.5 and row["kernel.name"] == "m4" and row["seed"] == 0
    assert (row["status"], row["reason"], row["nu_eff_ratio"], row["warnings"]) == \
        ("unstable", "why", 1.2, "a; b")
    assert lookup(cfg, "kernel.f") is None and lookup(cfg, "scheme.dt") == 0.25


def test_pareto_front_matches_the_definition_of_dominance():
    rng = np.random.default_rng(4)
    for _ in range(20):
        cost, err = rng.uniform(0, 1, 30), rng.uniform(0, 1, 30)
        cost[:5] = cost[5:10]  # ties in cost
        front = set(pareto_front(cost, err).tolist())
        dominated = {i for i in range(30) for j in range(30)
                     if cost[j] <= cost[i] and err[j] <= err[i] and (cost[j], err[j]) != (cost[i], err[i])}
        assert front == set(range(30)) - dominated


def test_markdown_table_by_hand():
    df = pd.DataFrame({"kernel": ["m4", "ell|iptic"], "f": [0.0, 0.6], "nu": [1.523456, np.nan]})
    assert markdown_table(df) == (
        "| kernel | f | nu |\n"
        "|:---|---:|---:|\n"
        "| m4 | 0 | 1.523 |\n"
        "| ell\\|iptic | 0.6 |  |\n")
