"""Running studies: resuming, failures, dying workers, a killed study, local against dask.

The runs are tiny Rayleigh flows (72 fluid particles, 8 steps). The ``warm`` fixture compiles
the numba loops once, so that the workers (fresh processes) load them from numba's cache.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from sphlab import config, registry
from sphlab.cli import main
from sphlab.registry import Registry
from sphlab.run import MACHINE_KEYS
from sphlab.scenes.rayleigh import Rayleigh
from sphlab.study.runner import run_study
from sphlab.study.store import TMP_MARK, Store

ROOT = Path(__file__).resolve().parents[1]
TINY = {"scene.length": 6, "scene.height": 12, "run.t_end": 2, "scheme.relax_steps": 5,
        "run.snapshots": 0, "run.figures": False, "scene.fit_from": 0.5, "run.sample_every": 0.5}
TIMING = list(MACHINE_KEYS)


@pytest.fixture(scope="module", autouse=True)
def warm():
    from sphlab.run import simulate

    cfg = config.load_config(ROOT / "configs/rayleigh.yaml", [f"{k}={v}" for k, v in TINY.items()])
    simulate(cfg)


def write_study(tmp_path, body: str, name="t", **extra_set) -> Path:
    sets = {**TINY, **extra_set}
    text = (f"name: {name}\nbase: {ROOT}/configs/rayleigh.yaml\nfigures: {{}}\n"
            f"set: {json.dumps(sets)}\n" + textwrap.dedent(body))
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


def metrics_mtimes(out: Path) -> dict:
    return {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/metrics.json")}


def test_rerun_runs_nothing_and_a_deleted_metrics_file_reruns_that_run_only(tmp_path):
    study = write_study(tmp_path, "grid: {scheme.iterations: [1, 2, 3]}\nseeds: [0, 1]\n")
    out = tmp_path / "out"
    first = run_study(study, out, workers=2, progress=False)
    assert (first.runs, first.already, first.counts["ok"]) == (6, 0, 6)
    before = metrics_mtimes(out)
    assert len(before) == 6

    again = run_study(study, out, workers=2, progress=False)
    assert again.already == 6 and sum(again.counts.values()) == 0
    assert metrics_mtimes(out) == before

    victim = sorted(before)[2]
    (out / "runs" / victim / "metrics.json").unlink()  # an interrupted run: files, no metrics
    third = run_study(study, out, workers=2, progress=False)
    assert third.already == 5 and sum(third.counts.values()) == 1
    after = metrics_mtimes(out)
    assert {k for k in after if after[k] != before[k]} == {victim}

    df = pd.read_csv(out / "results.csv")
    assert len(df) == 6 and set(df["status"]) == {"ok"}
    assert {"scheme.iterations", "seed", "nu_eff_ratio", "status", "reason", *TIMING} <= set(df.columns)
    assert sorted(zip(df["scheme.iterations"], df["seed"])) == [(n, s) for n in (1, 2, 3) for s in (0, 1)]


class BrokenRayleigh(Rayleigh):
    name = "broken_rayleigh"
    description = "a scene whose build raises (test only)"

    def build(self, kernel, rng):
        raise RuntimeError("boom in build")


class DyingRayleigh(Rayleigh):
    name = "dying_rayleigh"
    description = "a scene that kills its own process (test only)"

    def build(self, kernel, rng):
        # Only in a worker: validation builds every scene too (coarse, for the size estimate:
        # sphlab.limits), in the study's own process.
        if multiprocessing.parent_process() is None:
            return super().build(kernel, rng)
        os.kill(os.getpid(), signal.SIGKILL)


def _with_broken_scenes() -> dict:
    """The real plugins plus the two broken scenes."""
    real = registry.registries()
    regs = {fam: Registry(fam, reg.group, dict(reg.entries)) for fam, reg in real.items()}
    for cls in (BrokenRayleigh, DyingRayleigh):
        if cls.name not in regs["scene"].entries:
            regs["scene"].add(cls, "tests")
    return regs


def faulty_worker(config_dict, run_dir):
    """What a worker runs per run, in a worker that knows the broken scenes (they are no entry
    points, so a fresh worker process would not find them)."""
    from sphlab.study.executors import execute

    if "broken_rayleigh" not in registry.registries()["scene"].entries:
        registry._REGISTRIES = _with_broken_scenes()
    return execute(config_dict, run_dir)


@pytest.fixture
def broken_scenes(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRIES", _with_broken_scenes())
    yield


def test_a_raising_run_and_a_dying_worker_are_recorded_failed_and_the_study_goes_on(
        tmp_path, broken_scenes):
    study = write_study(tmp_path, """
        cases:
          - name: good
            seeds: [0, 1, 2]
          - name: raises
            set: {scene.name: broken_rayleigh}
          - name: dies
            set: {scene.name: dying_rayleigh}
          - name: after
            seeds: [5, 6]
    """)
    out = tmp_path / "out"
    res = run_study(study, out, workers=2, progress=False, target=faulty_worker)
    assert res.counts == {"ok": 5, "decoupled": 0, "unstable": 0, "failed": 2}
    df = pd.read_csv(out / "results.csv").set_index("case")
    assert (df.loc[["good", "after"], "status"] == "ok").all()
    assert df.loc["raises", "status"] == "failed"
    assert df.loc["raises", "reason"] == "RuntimeError: boom in build"
    assert "boom in build" in (out / "runs" / df.loc["raises", "run_id"] / "traceback.txt").read_text()
    assert df.loc["dies", "status"] == "failed" and "process" in df.loc["dies", "reason"]
    assert not [p for p in (out / "runs").iterdir() if TMP_MARK in p.name]
    # the reason names the run directory, and says the next start runs it again
    died = out / "runs" / df.loc["dies", "run_id"]
    assert str(died) in df.loc["dies", "reason"] and "runs it again" in df.loc["dies", "reason"]
    # a failed run is a result, but not one whose worker died: a rerun runs that one only
    again = run_study(study, out, workers=2, progress=False, target=faulty_worker)
    assert again.already == 6 and again.counts["failed"] == 1


def test_a_study_killed_mid_way_loses_nothing_and_duplicates_nothing(tmp_path):
    # 8 runs of 160 steps on 2 workers: when the first is done, six have not started
    study = write_study(tmp_path, "grid: {scheme.iterations: [1, 2, 3, 4]}\nseeds: [0, 1]\n",
                        **{"run.t_end": 40, "scene.length": 10, "scene.height": 20,
                           "run.sample_every": 10})
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "sphlab.cli", "study", str(study), "--out",
                             str(out), "--workers", "2", "--no-progress"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not metrics_mtimes(out) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(0.3)  # the workers die with the study (a run may finish in those milliseconds)
    done = metrics_mtimes(out)
    assert 1 <= len(done) < 8, "the kill should land mid-way"
    time.sleep(1.0)
    assert metrics_mtimes(out) == done, "a worker outlived the killed study"

    res = run_study(study, out, workers=2, progress=False)
    assert res.already == len(done) and sum(res.counts.values()) == 8 - len(done)
    after = metrics_mtimes(out)
    assert len(after) == 8 and all(after[k] == v for k, v in done.items())
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(after)  # no leftovers
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 8 and df["run_id"].is_unique and set(df["status"]) == {"ok"}


def test_local_and_dask_executors_give_the_same_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    study = write_study(tmp_path, "grid: {scheme.iterations: [1, 3]}\nseeds: [0, 1]\n")
    run_study(study, tmp_path / "local", executor="local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        res = run_study(study, tmp_path / "dask", executor="dask",
                        scheduler=cluster.scheduler_address, progress=False)
    assert res.counts["ok"] == 4
    local = pd.read_csv(tmp_path / "local" / "results.csv").drop(columns=TIMING)
    dask = pd.read_csv(tmp_path / "dask" / "results.csv").drop(columns=TIMING)
    assert "nu_eff_ratio" in local.columns and local["nu_eff_ratio"].notna().all()
    pd.testing.assert_frame_equal(local, dask, check_exact=True)


def test_report_is_rebuilt_from_the_stored_results_alone(tmp_path, capsys):
    study = write_study(tmp_path, "grid: {scheme.iterations: [1, 2]}\n")
    text = study.read_text().replace("figures: {}", "figures: [nu_eff_vs_f, profiles]")
    study.write_text(text)
    out = tmp_path / "out"
    run_study(study, out, workers=2, progress=False)
    table = (out / "results.csv").read_text()
    report = (out / "report.md").read_text()
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert {"nu_eff_vs_f.png", "fig12_delta_t.png", "fig13_delta_f.png"} <= set(figures)
    study.unlink()  # nothing but the results directory is left
    for p in [out / "results.csv", out / "report.md", *(out / "figures").iterdir()]:
        p.unlink()
    assert main(["report", str(out)]) == 0
    assert (out / "results.csv").read_text() == table
    assert (out / "report.md").read_text() == report
    assert sorted(p.name for p in (out / "figures").iterdir()) == figures
    assert "## Effective viscosity nu_eff / nu against kernel.f" in report


def test_report_of_a_directory_that_is_no_study_is_a_user_error(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "not a study directory" in capsys.readouterr().err


def test_two_studies_in_one_directory_at_once_are_refused(tmp_path):
    from sphlab.errors import UserError

    store = Store(tmp_path)
    with store.lock():
        with pytest.raises(UserError, match="another study is running"):
            with Store(tmp_path).lock():
                pass


def test_stability_map_ticks_only_the_cases_it_draws(tmp_path, monkeypatch):
    """A case that sweeps neither map axis is left out of the map, and so are its values
    from the axis labels (a 'fixed' tick with no marker, before)."""
    import matplotlib.pyplot as plt
    import pandas as pd

    from sphlab.study import figures

    df = pd.DataFrame({
        "case": ["annulus"] * 4 + ["channel"] * 2,
        "orientation.name": ["mean_flow", "mean_flow", "scene", "scene", "fixed", "fixed"],
        "seed": [0, 1, 0, 1, 0, 1],
        "status": ["unstable", "unstable", "ok", "unstable", "ok", "ok"],
    })
    seen = {}

    def keep(fig, path):
        ax = fig.axes[0]
        seen["y"] = [t.get_text() for t in ax.get_yticklabels()]
        seen["points"] = sum(len(c.get_offsets()) for c in ax.collections)
        plt.close(fig)

    monkeypatch.setattr(figures, "_save", keep)
    opts = type("Opts", (), {"x": "seed", "y": "orientation.name", "missing": 0.0})()
    assert figures.stability_map(df, ["orientation.name", "seed"], opts, tmp_path)
    assert seen["y"] == ["mean_flow", "scene"]
    assert seen["points"] == 4  # one marker per (seed, orientation) cell of the annulus


def test_stability_map_ticks_a_numeric_grid_at_its_own_values(tmp_path, monkeypatch):
    """Corrector iterations 1, 2, 4, 8 over dx 0.5, 0.75, 1: the ticks are those values, never
    a locator's 1.5 iterations or a dx of 0.6 that no run has."""
    import matplotlib.pyplot as plt
    import pandas as pd

    from sphlab.study import figures

    grid = [(dx, n) for dx in (0.5, 0.75, 1.0) for n in (1, 2, 4, 8)]
    df = pd.DataFrame({"case": "m4", "scene.dx": [g[0] for g in grid],
                       "scheme.iterations": [g[1] for g in grid], "status": "ok"})
    seen = {}

    def keep(fig, path):
        ax = fig.axes[0]
        seen["x"] = [t.get_text() for t in ax.get_xticklabels()]
        seen["y"] = [t.get_text() for t in ax.get_yticklabels()]
        plt.close(fig)

    monkeypatch.setattr(figures, "_save", keep)
    opts = type("Opts", (), {"x": "scene.dx", "y": "scheme.iterations", "missing": 0.0})()
    assert figures.stability_map(df, ["scene.dx", "scheme.iterations"], opts, tmp_path)
    assert seen["x"] == ["0.5", "0.75", "1"] and seen["y"] == ["1", "2", "4", "8"]


def test_stability_map_ticks_an_absent_key_none_not_zero(tmp_path, monkeypatch):
    """WCSPH has no corrector iterations: on an N axis its runs sit at the 'missing' place,
    ticked "none" (it read "0", an N no run had); where a run has that value (a kernel.f of
    0, or N = 0 itself), the tick keeps the number."""
    import matplotlib.pyplot as plt
    import pandas as pd

    from sphlab.study import figures

    def ticks(df):
        seen = {}

        def keep(fig, path):
            seen["y"] = [t.get_text() for t in fig.axes[0].get_yticklabels()]
            plt.close(fig)

        monkeypatch.setattr(figures, "_save", keep)
        opts = type("Opts", (), {"x": "scene.dx", "y": "scheme.iterations", "missing": 0.0})()
        assert figures.stability_map(df, ["scene.dx", "scheme.iterations"], opts, tmp_path)
        return seen["y"]

    df = pd.DataFrame({"case": "c", "scene.dx": [0.5, 1.0, 0.5, 1.0, 0.5, 1.0],
                       "scheme.iterations": [1, 1, 4, 4, None, None], "status": "ok"})
    assert ticks(df) == ["none", "1", "4"]
    assert ticks(df.fillna(0)) == ["0", "1", "4"]


def test_chart_cases_option_draws_only_those_cases(tmp_path, monkeypatch):
    """figures.nu_eff_vs_f.cases: the chart's series come from the named cases only (a stability
    study's dt and N sweeps would otherwise add one legend entry per combination)."""
    import matplotlib.pyplot as plt
    import pandas as pd

    from sphlab.study import figures
    from sphlab.study.spec import NuEffFigure

    df = pd.DataFrame({
        "case": ["f_dt"] * 4 + ["dt_N"] * 4,
        "kernel.f": [0.2, 0.4, 0.2, 0.4, None, None, None, None],
        "scheme.dt": [0.1, 0.1, 0.5, 0.5, 0.1, 0.5, 0.1, 0.5],
        "scheme.iterations": [4, 4, 4, 4, 1, 1, 8, 8],
        "status": ["ok"] * 8,
        "nu_eff_ratio": [1.1, 1.0, 1.2, 1.1, 1.3, 1.3, 1.2, 1.2],
    })
    seen = {}

    def keep(fig, path):
        seen["labels"] = fig.axes[0].get_legend_handles_labels()[1]
        plt.close(fig)

    monkeypatch.setattr(figures, "_save", keep)
    swept = ["kernel.f", "scheme.dt", "scheme.iterations"]
    figures.nu_eff_vs_f(df, swept, NuEffFigure(cases=["f_dt"]), tmp_path)
    series = [lab for lab in seen["labels"] if not lab.startswith("exact")]
    assert len(series) == 2 and all("dt" in lab for lab in series), seen["labels"]
    figures.nu_eff_vs_f(df, swept, NuEffFigure(), tmp_path)
    assert len([lab for lab in seen["labels"] if not lab.startswith("exact")]) == 6


def test_a_label_says_a_repeated_value_once():
    from sphlab.study.frame import label
    row = {"case": "m4", "kernel.name": "m4", "scheme.dt": 0.25}
    assert label(row, ["case", "kernel.name", "scheme.dt"]) == "m4, dt 0.25"


def test_no_series_is_left_without_a_name():
    """WCSPH has no corrector iterations: labelled by iterations alone its series would have
    an empty name; the case then comes back into every label."""
    import pandas as pd

    from sphlab.study.frame import distinct_columns, label
    rows = pd.DataFrame({"case": ["m4", "m4", "wcsph"], "scheme.iterations": [1, 4, None]})
    cols = distinct_columns(rows, ["case", "scheme.iterations"])
    names = [label(r, cols) for _, r in rows.iterrows()]
    assert all(names) and len(set(names)) == 3, names


def test_the_first_run_of_each_code_combination_goes_first():
    """Two workers starting two runs of the same new plugins compile the same loops twice; the
    first of each combination goes ahead, each group in study order, numbers never split."""
    from sphlab.study.executors import Job
    from sphlab.study.runner import compile_first

    def job(i, kernel, f, dt):
        return Job(f"r{i}", {"kernel": {"name": kernel, "f": f}, "scheme": {"name": "dh", "dt": dt}},
                   Path(f"r{i}"))

    jobs = [job(0, "m4", 0.0, 0.1), job(1, "m4", 0.0, 0.2), job(2, "elliptic", 0.3, 0.1),
            job(3, "elliptic", 0.6, 0.1), job(4, "m4", 0.0, 0.3), job(5, "wendland", 0.0, 0.1)]
    order = [j.id for j in compile_first(jobs)]
    assert order == ["r0", "r2", "r5", "r1", "r3", "r4"]
    assert sorted(order) == sorted(j.id for j in jobs)
    # the firsts of one scheme and kernel (walls apart) in turn with another scheme's
    def run(i, scheme, walls):
        return Job(f"s{i}", {"kernel": {"name": "m4"}, "scheme": {"name": scheme},
                             "wall_model": {"name": walls}}, Path(f"s{i}"))

    jobs = [run(0, "dh", "full"), run(1, "dh", "normal_only"), run(2, "dh", "full"),
            run(3, "wcsph", "full"), run(4, "wcsph", "normal_only"), run(5, "edac", "full")]
    assert [j.id for j in compile_first(jobs)] == ["s0", "s3", "s5", "s1", "s4", "s2"]
    # and the longest of a scheme's firsts (t_end / dt) ahead of its shorter ones
    jobs[1].config["run"] = {"t_end": 100.0}
    jobs[1].config["scheme"]["dt"] = 0.05
    assert [j.id for j in compile_first(jobs)] == ["s1", "s3", "s5", "s0", "s4", "s2"]


def test_a_run_without_t_end_is_timed_by_its_scenes_default_duration():
    """The paper's channel runs leave t_end to the scene: its default duration (the parabolic
    channel's 2400, 48000 steps at dt = 0.05) puts it ahead of a shorter run of its scheme."""
    from sphlab.study.executors import Job
    from sphlab.study.runner import compile_first

    def run(i, scene, run_section):
        return Job(f"p{i}", {"scene": {"name": scene}, "scheme": {"name": "dh", "dt": 0.05},
                             "kernel": {"name": "m4"}, "run": run_section}, Path(f"p{i}"))

    jobs = [run(0, "rayleigh", {"t_end": 250.0}), run(1, "parabolic_channel", {"t_end": None})]
    assert [j.id for j in compile_first(jobs)] == ["p1", "p0"]
