"""The CLI for a new user: --version, help with examples, study --dry-run, validate on a study,
and the configs and studies shipped with the package, usable by name and copied out."""

from __future__ import annotations

import json
import shlex
import tomllib
from pathlib import Path

import pytest
import yaml

import sphlab
from sphlab import shipped
from sphlab.cli import DESCRIPTIONS, build_parser, main
from sphlab.study import sweep

REPO = Path(__file__).resolve().parents[1]


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"sphlab {sphlab.__version__}"


def test_every_subcommand_has_a_description_and_an_example_that_parses():
    parser = build_parser()
    subs = next(a for a in parser._actions if a.dest == "command").choices
    assert set(subs) == set(DESCRIPTIONS)
    for name, sub in subs.items():
        text = sub.format_help()
        assert " ".join(DESCRIPTIONS[name][0].split()) in " ".join(text.split()), name
        assert "example:" in text and max(map(len, text.splitlines())) <= 80, name
        for example in DESCRIPTIONS[name][1].split("\n"):
            words = shlex.split(example.split("|")[0])
            assert words[:2] == ["sphlab", name]
            parser.parse_args(words[1:])  # a wrong example exits 2 here


def test_license_is_the_mit_license_pyproject_names():
    meta = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert meta["license"] == "MIT" and meta["license-files"] == ["LICENSE"]
    assert (REPO / "LICENSE").read_text().startswith("MIT License\n")


def test_study_dry_run_counts_what_exists_and_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    study, runs = sweep.load(REPO / "studies" / "paper.yaml")
    ids = list(dict.fromkeys(r.id for r in runs))
    done = tmp_path / "res" / "runs" / ids[0]
    done.mkdir(parents=True)
    (done / "metrics.json").write_text('{"status": "ok"}')
    (tmp_path / "res" / "runs" / ids[1]).mkdir()  # interrupted: no metrics.json
    before = sorted(tmp_path.rglob("*"))
    assert main(["study", str(REPO / "studies" / "paper.yaml"), "--out", "res", "--dry-run"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == (f"study paper: valid; {len(runs)} points, {len(ids)} runs; in res: "
                     f"1 done, {len(ids) - 1} would run")
    assert sorted(tmp_path.rglob("*")) == before  # no study.json, no lock, no results/


def test_study_dry_run_rejects_a_bad_study(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nbase: configs/rayleigh.yaml\ngrid:\n  kernel.h: [1, -2]\n")
    assert main(["study", str(bad), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "kernel.h" in err
    assert not (tmp_path / "results").exists()


def test_validate_recognises_a_study_file(capsys):
    assert main(["validate", str(REPO / "studies" / "quick.yaml")]) == 0
    out = capsys.readouterr().out
    study, runs = sweep.load(REPO / "studies" / "quick.yaml")
    assert f"a valid study 'quick': {len(study.cases)} case(s), {len(runs)} points" in out


def test_shipped_files_are_the_repository_ones():
    for kind in shipped.KINDS:
        repo = sorted(p.stem for p in (REPO / kind).glob("*.yaml"))
        assert shipped.names(kind) == repo and len(repo) > 5
        for name in repo:
            assert (shipped.folder(kind) / f"{name}.yaml").read_text() == \
                (REPO / kind / f"{name}.yaml").read_text()


def test_names_resolve_to_shipped_files_and_paths_win(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert Path(shipped.resolve("rayleigh", "configs")).samefile(REPO / "configs/rayleigh.yaml")
    assert Path(shipped.resolve("quick.yaml", "studies")).samefile(REPO / "studies/quick.yaml")
    (tmp_path / "rayleigh").write_text("scene: {name: annulus}\n")  # a file of that name wins
    assert shipped.resolve("rayleigh", "configs") == "rayleigh"
    assert shipped.resolve("nosuch", "configs") == "nosuch"


def test_run_and_study_by_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # no configs/ here: the names must come from the package
    rc = main(["run", "rayleigh", "--out", "r", "--no-progress", "--set", "run.t_end=0.5",
               "--set", "run.figures=false", "--set", "scene.length=8", "--set",
               "scene.height=8", "--set", "scheme.relax_steps=2"])
    assert rc == 0
    assert yaml.safe_load((tmp_path / "r" / "config.yaml").read_text())["viscosity"]["nu"] == 0.15
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["status"] == "ok"
    assert main(["study", "quick", "--dry-run"]) == 0
    assert "study quick: valid;" in capsys.readouterr().out
    assert main(["run", "nosuch", "--out", "x"]) == 2


def test_copy_out_a_study_with_its_configs(tmp_path, capsys, monkeypatch):
    assert main(["copy", "quick", "--to", str(tmp_path / "w")]) == 0
    copied = {p.relative_to(tmp_path / "w").as_posix() for p in (tmp_path / "w").rglob("*.yaml")}
    study = yaml.safe_load((REPO / "studies/quick.yaml").read_text())
    bases = {c["base"] for c in study["cases"]}
    assert copied == {"studies/quick.yaml"} | bases
    monkeypatch.chdir(tmp_path)  # the copy validates on its own, away from the repository
    assert main(["validate", "-q", "w/studies/quick.yaml"]) == 0
    capsys.readouterr()
    assert main(["copy", "quick", "--to", str(tmp_path / "w")]) == 2  # no silent overwrite
    assert "exists already" in capsys.readouterr().err
    assert main(["copy", "nosuch"]) == 2


def test_copy_into_a_place_that_cannot_be_written_is_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("not a directory")
    assert main(["copy", "rayleigh", "--to", str(tmp_path / "file")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --to {tmp_path / 'file'}: cannot write") and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
