"""`sphlab report --compare A B` on two real study directories: runs matched on what they are
(not their run ids), a changed setting shows up as moved metrics, identical runs as none, and
runs on one side only are counted."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from sphlab.cli import main
from sphlab.study.compare import compare, load_results

REPO = Path(__file__).resolve().parents[1]
COST = {"loop_time_s", "particle_steps_per_s"}  # a timing moves between any two runs

CASE = """  - name: {name}
    base: {repo}/configs/rayleigh.yaml
    set: {{scene.length: 6, scene.height: 12, run.t_end: 8, run.sample_every: 2,
           scene.fit_from: 2, scheme.relax_steps: 10, viscosity.nu: {nu}}}
"""


def _study(path: Path, cases: list[tuple[str, float]]) -> Path:
    body = "name: cmp\nset: {run.snapshots: 0, run.figures: false}\ncases:\n"
    body += "".join(CASE.format(name=n, repo=REPO, nu=nu) for n, nu in cases)
    body += "metrics: [nu_eff_ratio]\nfigures: {}\n"
    path.write_text(body)
    return path


@pytest.fixture(scope="module")
def two_studies(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("compare")
    a = _study(tmp / "a.yaml", [("same", 0.15), ("changed", 0.15)])
    b = _study(tmp / "b.yaml", [("same", 0.15), ("changed", 0.3), ("new", 0.15)])
    for study, out in ((a, "A"), (b, "B")):
        assert main(["study", str(study), "--out", str(tmp / out), "--workers", "1",
                     "--no-progress"]) == 0
    return tmp / "A", tmp / "B"


def test_compare_two_study_directories(two_studies, capsys):
    a, b = two_studies
    ra, rb = load_results(a), load_results(b)
    assert set(ra["run_id"]) != set(rb["run_id"])  # the changed case's config hashes anew
    res = compare(ra, rb)
    moved = res["moved"]
    # the same config on both sides computes the same bits: only its timings move
    assert set(moved.loc[moved["case"] == "same", "metric"]) <= COST
    changed = moved[moved["case"] == "changed"].set_index("metric")
    for m in ("nu", "nu_eff"):  # nu is a setting, left out; nu_eff is measured and moved
        assert (m in changed.index) == (m == "nu_eff")
    mine = ra.loc[ra["case"] == "changed", "nu_eff"].iloc[0], \
        rb.loc[rb["case"] == "changed", "nu_eff"].iloc[0]
    assert changed.loc["nu_eff", "a"] == pytest.approx(mine[0])
    assert changed.loc["nu_eff", "change"] == pytest.approx(mine[1] - mine[0])
    assert res["only_b"] == {"new": 1} and res["only_a"] == {}
    assert [c for c, _, _ in res["setup"]["changed"]] == ["nu"] and "same" not in res["setup"]
    # the command: the study directories or their results.csv files alike
    out_csv = a.parent / "moved.csv"
    assert main(["report", "--compare", str(a / "results.csv"), str(b), "--csv", str(out_csv),
                 "--metrics", "nu_eff,nu_eff_ratio"]) == 0
    page = capsys.readouterr().out
    assert "## same\n\nNo metric moved (2 compared)." in page
    assert "| nu_eff |" in page and "Runs only in" in page and "new (1)" in page
    assert "Set up differently (not like for like): nu 0.15 -> 0.3." in page
    assert set(pd.read_csv(out_csv)["case"]) == {"changed"}


@pytest.mark.parametrize("args, message", [
    (["report"], "give DIR, or --compare A B"),
    (["report", "x", "--compare", "a", "b"], "give DIR, or --compare A B"),
    (["report", "--compare", "nowhere", "nowhere"], "nowhere: no results.csv"),
])
def test_compare_refuses_in_one_line(args, message, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_a_metric_missing_on_one_side_is_named(two_studies, capsys):
    a, b = two_studies
    assert main(["report", "--compare", str(a), str(b), "--metrics", "nu_eff,nope"]) == 2
    assert "not in both tables: nope" in capsys.readouterr().err
