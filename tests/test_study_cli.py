"""`sphlab study` and `sphlab report` at the command line: user errors are one line each, exit 2,
and nothing runs when any run's config is invalid."""

from __future__ import annotations

from pathlib import Path

import pytest

from sphlab.cli import main

ROOT = Path(__file__).resolve().parents[1]


def study(tmp_path, body: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(f"name: s\nbase: {ROOT}/configs/rayleigh.yaml\n" + body)
    return path


@pytest.mark.parametrize("body, args, message", [
    ("grid: {kernel.h: [1.0, -2.0]}\n", [], "s.yaml:3: kernel.h:"),
    ("grid: {scheme.dt: [0.1]}\n", ["--workers", "0"], "--workers 0"),
    ("grid: {scheme.dt: [0.1]}\n", ["--scheduler", "tcp://127.0.0.1:1"], "--scheduler is for"),
    ("grid: {scheme.dt: [0.1]}\n", ["--set", "kernel.hh=1"], "kernel.hh: unknown key"),
    ("gird: {scheme.dt: [0.1]}\n", [], "s.yaml:3: gird: unknown key"),
])
def test_user_errors_exit_2_with_one_line_each_and_run_nothing(tmp_path, capsys, body, args, message):
    out = tmp_path / "out"
    assert main(["study", str(study(tmp_path, body)), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert all(line.startswith("error: ") for line in err.strip().splitlines())
    assert not out.exists()


def test_a_missing_study_file_is_a_user_error(tmp_path, capsys):
    assert main(["study", str(tmp_path / "nope.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_an_unreachable_dask_scheduler_is_a_user_error(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    from sphlab.study.executors import DaskExecutor

    monkeypatch.setattr(DaskExecutor, "connect_timeout", "1s")
    path = study(tmp_path, "grid: {run.t_end: [1]}\nset: {scheme.relax_steps: 1, run.figures: false}\n")
    code = main(["study", str(path), "--out", str(tmp_path / "o"), "--executor", "dask",
                 "--scheduler", "tcp://127.0.0.1:9", "--no-progress"])
    assert code == 2 and "cannot reach the dask scheduler" in capsys.readouterr().err


def test_an_out_path_that_is_a_file_is_a_user_error(tmp_path, capsys):
    path = study(tmp_path, "grid: {scheme.dt: [0.1]}\n")
    (tmp_path / "file").write_text("")
    assert main(["study", str(path), "--out", str(tmp_path / "file")]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err
