"""Bad input through `sphlab validate` and `sphlab run`: one `error:` line per problem naming the
file, the key and what is allowed, exit 2, no traceback, nothing written.

Runs against the installed plugins (the real registries). The rows are the issue's list; the
property-based tests at the end feed mutated configs and random YAML text to both commands and
accept only a clean result (exit 0 or 1, metrics.json written) or a clean error (exit 2).
Every run here is tiny: a 6 x 8 Rayleigh channel for two steps (about 50 particles).
"""

from __future__ import annotations

import io
import json
import math
import os
import tempfile
from contextlib import redirect_stderr, redirect_stdout
from datetime import timedelta
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphlab.cli import main
from sphlab.registry import registries

# The tiny run: a Rayleigh channel of 6 x 8 spacings, two relaxation steps, two time steps.
TINY = {
    "scene": {"name": "rayleigh", "length": 6.0, "height": 8.0},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 2,
               "correction": 1.6, "relax_steps": 2},
    "kernel": {"name": "m4"},
    "wall_model": {"name": "normal_only"},
    "viscosity": {"name": "morris", "nu": 0.15},
    "run": {"t_end": 0.5, "snapshots": 0, "figures": False},
}


def cli(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


def clean_errors(rc: int, err: str) -> list[str]:
    """The problems of a clean error: exit 2, only `error: ` lines, no traceback."""
    assert rc == 2, err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert lines and all(line.startswith("error: ") for line in lines), err
    return [line[len("error: "):] for line in lines]


def write(tmp_path: Path, data, name="run.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture
def tiny(tmp_path) -> Path:
    return write(tmp_path, TINY, "tiny.yaml")


# ---------------------------------------------------------------------------------------------
# The rows: (id, yaml text or None for the tiny config, --set overrides, expected text)

ROWS = [
    ("yaml-syntax", "scene:\n  name: rayleigh\nkernel: m4: x\n", [],
     ["{path}:3:11: YAML syntax error: "]),
    ("yaml-tab", "scene:\n\tname: rayleigh\n", [], ["{path}:2:1: YAML syntax error: "]),
    ("unknown-key", None, ["scene.lenght=6"],
     ["{path}: scene.lenght: unknown key; did you mean 'length'?"]),
    ("unknown-top-key", "scene: rayleigh\nkernal: m4\n", [],
     ["{path}:2: kernal: unknown key; did you mean 'kernel'?"]),
    ("wrong-type-number", None, ["scene.length=long"],
     ["{path}: scene.length: Input should be a valid number", "(got 'long')"]),
    ("wrong-type-bool", None, ["run.figures=maybe"],
     ["{path}: run.figures: Input should be a valid boolean", "(got 'maybe')"]),
    ("wrong-type-section", "scene: rayleigh\nrun: 3\n", [],
     ["{path}:2: run: Input should be a valid dictionary"]),
    ("f-at-1", None, ["kernel.name=elliptic", "kernel.f=1"],
     ["{path}: kernel.f: Input should be less than 1 (got 1)"]),
    ("f-above-1", None, ["kernel.name=elliptic", "kernel.f=1.5"],
     ["{path}: kernel.f: Input should be less than 1 (got 1.5)"]),
    ("dt-zero", None, ["scheme.dt=0"],
     ["{path}: scheme.dt: Input should be greater than 0 (got 0)"]),
    ("dt-negative", None, ["scheme.dt=-0.1"],
     ["{path}: scheme.dt: Input should be greater than 0 (got -0.1)"]),
    ("iterations-zero", None, ["scheme.iterations=0"],
     ["{path}: scheme.iterations: Input should be greater than or equal to 1 (got 0)"]),
    ("nu-negative", None, ["viscosity.nu=-0.1"],
     ["{path}: viscosity.nu: Input should be greater than or equal to 0 (got -0.1)"]),
    ("t_end-infinite", None, ["run.t_end=.inf"],
     ["{path}: run.t_end: inf is not allowed: the value must be a finite number"]),
    ("h-infinite", None, ["kernel.h=.inf"],
     ["{path}: kernel.h: inf is not allowed: the value must be a finite number"]),
    ("length-nan", None, ["scene.length=.nan"], ["{path}: scene.length: ", "(got nan)"]),
    # the minimum image needs period >= 2 (kernel radius + skin): 2 (2 + 0.3) = 4.6 for M4
    ("period-below-support", None, ["scene.length=4", "scheme.skin=0.3"],
     ["{path}: scene.length: 4 is too short for kernel 'm4': the periodic length must be at least "
      "2 (kernel radius 2 + neighbour skin 0.3) = 4.6; raise scene.length or lower kernel.h"]),
    ("period-elliptic", None, ["kernel.name=elliptic", "kernel.f=0.6", "scheme.skin=0.3"],
     ["{path}: scene.length: 6 is too short for kernel 'elliptic'",
      "2 (kernel radius 3.16228 + neighbour skin 0.3) = 6.92456"]),
    ("period-skin", None, ["scheme.skin=1.5"],
     ["{path}: scene.length: 6 is too short", "neighbour skin 1.5) = 7;"]),
    ("annulus-r_out-at-r_in", "scene:\n  name: annulus\n  r_in: 30\n  r_out: 30\n", [],
     ["{path}:1: scene: ", "r_out (30.0) must exceed r_in + 2 dx (32.0)"]),
    ("annulus-r_out-below-r_in", "scene:\n  name: annulus\n  r_in: 30\n  r_out: 20\n", [],
     ["r_out (20.0) must exceed r_in + 2 dx (32.0)"]),
    ("annulus-no-room-for-inner-wall", "scene:\n  name: annulus\n  r_in: 1\n  r_out: 10\n", [],
     ["{path}: scene.r_in: 1 leaves no room inside for the inner wall that kernel 'm4' (radius 2)"
      " needs: r_in must be at least 2"]),
    ("unknown-kernel", None, ["kernel.name=m5"],
     ["{path}:", ": kernel.name: unknown kernel 'm5'; registered: m4, "]),
    ("unknown-scene", "scene: raleigh\n", [],
     ["{path}:1: scene.name: unknown scene 'raleigh'; registered: rayleigh, "]),
    ("unknown-orientation", None, ["orientation=mean-flow"],
     ["{path}: orientation.name: unknown orientation 'mean-flow'; registered: mean_flow, "]),
    ("section-without-name", "scene:\n  length: 6\n", [],
     ["{path}:1: scene: a scene section needs a 'name'; registered: "]),
    ("missing-scene", "kernel: m4\n", [], ["{path}: scene: required, but missing"]),
    ("delta-needs-continuity", None,
     ["scheme.name=wcsph", "scheme.density=summation", "scheme.delta=0.1"],
     ["{path}:", "scheme: ", "delta-SPH (delta > 0) diffuses the continuity density; with "
      "density: summation set delta: 0"]),
    ("duplicate-key", "scene: rayleigh\nkernel: m4\nkernel: elliptic\n", [],
     ["{path}:3: kernel: duplicate key (first at line 2)"]),
    ("top-level-list", "- scene\n", [], ["{path}: expected a mapping of sections at the top"]),
    # a malformed --set is about the command line, not the file
    ("malformed-set", None, ["kernel.h"], ["--set 'kernel.h': expected KEY=VALUE, e.g. "]),
]


def _row_config(tmp_path, text):
    return write(tmp_path, TINY if text is None else text, "row.yaml")


@pytest.mark.parametrize("text,overrides,expected", [r[1:] for r in ROWS], ids=[r[0] for r in ROWS])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_bad_input_row(tmp_path, command, text, overrides, expected):
    path = _row_config(tmp_path, text)
    out = tmp_path / "out"
    extra = ["--out", out, "--no-progress"] if command == "run" else []
    sets = [a for o in overrides for a in ("--set", o)]
    rc, stdout, err = cli(command, path, *extra, *sets)
    (msg,) = clean_errors(rc, err)  # one problem, one line
    for piece in expected:
        assert piece.format(path=path) in msg, msg
    assert not out.exists()  # a refused run writes nothing


def test_several_problems_are_all_reported(tmp_path, tiny):
    rc, _, err = cli("validate", tiny, "--set", "scheme.dt=0", "--set", "viscosity.nu=-1",
                     "--set", "kernel.hh=2")
    msgs = clean_errors(rc, err)
    assert len(msgs) == 3
    assert {m.split(": ")[1] for m in msgs} == {"scheme.dt", "viscosity.nu", "kernel.hh"}


def test_check_problems_name_each_file(tmp_path):
    """The cross-plugin checks run for every file given to validate, each line naming its file."""
    short = {**TINY, "scene": {"name": "rayleigh", "length": 3.0, "height": 8.0}}
    a, b = write(tmp_path, short, "a.yaml"), write(tmp_path, short, "b.yaml")
    rc, _, err = cli("validate", a, b)
    msgs = clean_errors(rc, err)
    assert [m.split(": ")[0] for m in msgs] == [str(a), str(b)]
    assert all("scene.length: 3 is too short" in m for m in msgs)


def test_missing_config_file(tmp_path):
    for command, extra in (("validate", []), ("run", ["--out", tmp_path / "o"])):
        rc, _, err = cli(command, tmp_path / "nope.yaml", *extra)
        assert clean_errors(rc, err) == [f"{tmp_path / 'nope.yaml'}: no such file"]


def test_scheme_bound_that_needs_the_scene_is_a_clean_error(tmp_path, tiny):
    """WCSPH's CFL bound needs the scene's reference speed: checked when the run starts."""
    out = tmp_path / "out"
    rc, _, err = cli("run", tiny, "--out", out, "--no-progress", "--set", "scheme.name=wcsph",
                     "--set", "scheme.dt=1", "--set", "scheme.relax_steps=0")
    msgs = clean_errors(rc, err)
    assert any(m.startswith(f"{tiny}: scheme.dt: 1 exceeds the wcsph CFL time-step bound 0.02273")
               for m in msgs), msgs
    assert not out.exists()


# ---------------------------------------------------------------------------------------------
# --out DIR


def test_out_dir_with_another_runs_results(tmp_path, tiny):
    out = tmp_path / "out"
    assert cli("run", tiny, "--out", out, "--no-progress")[0] == 0
    # The same config again: a rerun, allowed.
    assert cli("run", tiny, "--out", out, "--no-progress")[0] == 0
    first = (out / "metrics.json").read_text()
    # Another config: refused, with the keys that differ; the results stay as they were.
    rc, _, err = cli("run", tiny, "--out", out, "--no-progress", "--set", "seed=4",
                     "--set", "kernel.h=0.9")
    (msg,) = clean_errors(rc, err)
    assert msg == (f"--out {out}: holds another run's results with a different config "
                   f"(kernel.h, seed differ); choose another directory, or pass --force to "
                   f"replace them")
    assert (out / "metrics.json").read_text() == first
    # --force replaces them, and no file of the old run survives as this run's.
    (out / "traceback.txt").write_text("from an old failed run")
    rc, _, err = cli("run", tiny, "--out", out, "--no-progress", "--set", "seed=4", "--force")
    assert rc == 0, err
    assert yaml.safe_load((out / "config.yaml").read_text())["seed"] == 4
    assert not (out / "traceback.txt").exists()
    assert json.loads((out / "metrics.json").read_text())["status"] == "ok"


def test_out_dir_holding_a_study_or_other_files(tmp_path, tiny):
    study = tmp_path / "study"
    study.mkdir()
    (study / "study.json").write_text("{}")
    rc, _, err = cli("run", tiny, "--out", study, "--no-progress")
    assert clean_errors(rc, err) == [f"--out {study}: holds a study's results (study.json); "
                                     f"choose another directory, or pass --force to replace them"]
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    rc, _, err = cli("run", tiny, "--out", other, "--no-progress")
    (msg,) = clean_errors(rc, err)
    assert msg.startswith(f"--out {other}: is not empty and holds no run (no config.yaml)")
    assert "--force" in msg
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli("run", tiny, "--out", empty, "--no-progress")[0] == 0


def test_out_is_a_file_or_below_one(tmp_path, tiny):
    f = tmp_path / "file"
    f.write_text("x")
    rc, _, err = cli("run", tiny, "--out", f, "--no-progress")
    assert clean_errors(rc, err) == [f"--out {f}: exists and is not a directory"]
    rc, _, err = cli("run", tiny, "--out", f / "sub", "--no-progress")
    (msg,) = clean_errors(rc, err)
    assert msg.startswith(f"--out {f / 'sub'}: cannot create the directory: ")


# ---------------------------------------------------------------------------------------------
# Property-based: mutated configs and random YAML text give a clean result or a clean error

EXAMPLES = int(os.environ.get("SPHLAB_FUZZ_EXAMPLES", "60"))
FUZZ = settings(max_examples=EXAMPLES, deadline=timedelta(seconds=20), database=None,
                derandomize="SPHLAB_FUZZ_EXAMPLES" not in os.environ,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

# Keys that bound a run's cost: never deleted, renamed or set to null (the scene's paper
# defaults would make a fuzzed run long); any other value they take is still fuzzed.
SIZE_KEYS = {("scene", "length"), ("scene", "height"), ("run", "t_end"), ("run",)}
# No value here makes a run larger than ~600 particles or ~30 steps (see SIZE_KEYS).
VALUES = [-1, 0, 0.3, 1, 2.5, 7, -0.5, math.nan, math.inf, -math.inf, "x", "", None, True,
          False, [1, 2], {"a": 1}, "m4", "rayleigh", "1e-3"]
# YAML text edits: no digits, so that an edit cannot turn 6 into 6000.
CHARS = list(":-[]{},#&*!|>'\"%@` \t\n\x07\xe9.eE_") + ["\n  ", ": ", "- ", "null"]


def _plugin_names() -> list[str]:
    names = [n for reg in registries().values() for n in reg.names()]
    return names + [n[:-1] for n in names] + [n.upper() for n in names[:3]]


def _plugin_keys() -> list[str]:
    keys = {k for reg in registries().values() for e in reg.entries.values()
            for k in e.cls.Params.model_fields}
    return sorted(keys | {"t_end", "snapshots", "figures", "threads", "monitor", "seed", "name"})


def _paths(node, prefix=()):
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append(prefix + (k,))
            out.extend(_paths(v, prefix + (k,)))
    return out


def _parent(data, path):
    node = data
    for k in path[:-1]:
        node = node[k]
    return node


# Operations, weighted towards configs that still run (with odd values) over outright errors.
OPS = ["scale"] * 4 + ["value"] * 2 + ["plugin"] * 2 + ["insert", "rename", "delete"]
# Factors for the numbers already there: at most 3 ** 3 = 27 times the tiny run's size.
FACTORS = [0.0, -1.0, 0.5, 2.0, 3.0]


@st.composite
def mutated(draw):
    data = json.loads(json.dumps(TINY))
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(OPS))
        path = draw(st.sampled_from(_paths(data)))
        parent = _parent(data, path)
        old = parent[path[-1]]
        if op == "scale" and isinstance(old, (int, float)) and not isinstance(old, bool):
            parent[path[-1]] = type(old)(old * draw(st.sampled_from(FACTORS)))
        elif op == "value":
            value = draw(st.sampled_from(VALUES))
            parent[path[-1]] = 0.3 if value is None and path in SIZE_KEYS else value
        elif op == "plugin":
            family = path[0]
            own = registries()[family].names() if family in registries() else []
            name = draw(st.sampled_from(own or _plugin_names()) | st.sampled_from(_plugin_names()))
            if isinstance(data.get(family), dict):
                data[family]["name"] = name
            else:
                data[family] = name
        elif op == "insert":
            key = draw(st.sampled_from(_plugin_keys()) | st.text("abcdefghijklmnopqrstuvwxyz_.",
                                                                  min_size=1, max_size=8))
            (parent if len(path) > 1 else data)[key] = draw(st.sampled_from(VALUES))
        elif op == "rename" and path not in SIZE_KEYS:
            new = draw(st.sampled_from(_plugin_keys()) | st.text("abcdehlmnrstu_", max_size=6))
            parent[new] = parent.pop(path[-1])
        elif op == "delete" and path not in SIZE_KEYS:
            del parent[path[-1]]
    return data


def _yaml_text(data) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


@st.composite
def edited_text(draw):
    text = _yaml_text(TINY)
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["insert", "delete", "replace"]))
        c = draw(st.sampled_from(CHARS))
        if op == "insert":
            text = text[:i] + c + text[i:]
        elif op == "delete":
            text = text[:i] + text[i + 1:]
        else:
            text = text[:i] + c + text[i + 1:]
    return text


def assert_clean(path: Path, out: Path) -> None:
    """validate and run: a clean error (exit 2), or valid and a run with its metrics.json."""
    rc, _, err = cli("validate", "-q", path)
    if rc != 0:
        clean_errors(rc, err)
    rc_run, _, err = cli("run", path, "--out", out, "--no-progress")
    assert "Traceback" not in err, err
    if rc_run == 2:
        clean_errors(rc_run, err)
        assert not out.exists() or not any(out.iterdir()), "a refused run wrote files"
        return
    assert rc == 0, f"`sphlab validate` refused a config that `sphlab run` ran:\n{err}"
    assert rc_run in (0, 1), err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] in ("ok", "unstable", "failed")
    assert (rc_run == 1) == (metrics["status"] == "failed")
    if metrics["status"] == "failed":
        assert (out / "traceback.txt").exists()


@pytest.fixture(scope="module")
def warm():
    """One run first, so that the examples' deadline does not pay for loading compiled code."""
    with tempfile.TemporaryDirectory() as d:
        path = write(Path(d), TINY)
        assert cli("run", path, "--out", Path(d) / "o", "--no-progress")[0] == 0


def _fuzz(text: str) -> None:
    with tempfile.TemporaryDirectory(prefix="sphlab-fuzz-") as d:
        assert_clean(write(Path(d), text), Path(d) / "out")


@FUZZ
@given(data=mutated())
def test_mutated_configs_give_clean_outcomes(warm, data):
    _fuzz(_yaml_text(data))


@FUZZ
@given(text=edited_text())
def test_edited_yaml_text_gives_clean_outcomes(warm, text):
    _fuzz(text)


@FUZZ
@given(text=st.text(max_size=120))
def test_random_text_gives_clean_outcomes(warm, text):
    _fuzz(text)
