"""The `sphlab` command: `plugins` and `validate`, in process and as a real subprocess.

A user's mistake must print `error: ...` lines on stderr and exit 2, never a traceback.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from sphlab.cli import main

SPHLAB = Path(sys.executable).parent / "sphlab"

GOOD = "scene:\n  name: channel\n  width: 20\nkernel: m4\n"
BAD = "scene:\n  name: channel\n  widht: 20\nkernel:\n  name: m4\n  h: -1\n"


def write(tmp_path, text, name):
    p = tmp_path / name
    p.write_text(text)
    return p


def assert_user_errors(err: str, n: int | None = None):
    lines = err.strip().splitlines()
    assert lines and all(line.startswith("error: ") for line in lines), err
    assert "Traceback" not in err
    if n is not None:
        assert len(lines) == n, err
    return [line[len("error: "):] for line in lines]


# ---------------------------------------------------------------------------------------------
# In process


def test_plugins_lists_m4(capsys):
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "kernel:" in out
    kernel_block = out.split("\nkernel:\n", 1)[1].split("\nwall_model:", 1)[0]
    assert "\n  m4 " in "\n" + kernel_block
    assert "h: float = 1.0" in out  # the parameters are listed with type and default


def test_plugins_json(capsys):
    assert main(["plugins", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    m4 = data["kernel"]["m4"]
    assert "M4" in m4["description"]
    (h,) = [p for p in m4["params"] if p["key"] == "h"]
    assert (h["type"], h["default"]) == ("float", 1.0)
    assert set(data) >= {"scene", "scheme", "kernel", "wall_model", "viscosity", "orientation"}


@pytest.mark.usefixtures("fake_registries")
def test_plugins_with_fake_registries(capsys):
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    for name in ["channel", "annulus", "density_homogenization", "isph", "elliptic_m4", "morris"]:
        assert f"  {name} " in out


@pytest.mark.usefixtures("fake_registries")
def test_validate_good_prints_the_resolved_config(tmp_path, capsys):
    path = write(tmp_path, GOOD, "good.yaml")
    assert main(["validate", str(path), "--set", "scheme.C=2.5"]) == 0
    out = capsys.readouterr().out
    header, body = out.split("\n", 1)
    assert header == f"# {path}: valid; resolved:"
    resolved = yaml.safe_load(body)
    assert resolved["scene"] == {"width": 20.0, "nx": 20, "walls": {"rows": 3, "spacing": 1.0},
                                 "name": "channel"}
    assert resolved["scheme"]["C"] == 2.5
    assert resolved["kernel"]["name"] == "m4"


@pytest.mark.usefixtures("fake_registries")
def test_validate_bad_exits_2_with_one_line_per_problem(tmp_path, capsys):
    path = write(tmp_path, BAD, "bad.yaml")
    assert main(["validate", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    msgs = assert_user_errors(captured.err, n=2)
    assert msgs[0].startswith(f"{path}:3: scene.widht: unknown key; did you mean 'width'?")
    assert msgs[1].startswith(f"{path}:6: kernel.h: ") and msgs[1].endswith("(got -1)")


@pytest.mark.usefixtures("fake_registries")
def test_validate_several_files(tmp_path, capsys):
    good = write(tmp_path, GOOD, "good.yaml")
    bad = write(tmp_path, BAD, "bad.yaml")
    missing = tmp_path / "missing.yaml"
    assert main(["validate", "-q", str(good), str(bad), str(missing)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # -q: problems only
    msgs = assert_user_errors(captured.err, n=3)
    assert msgs[-1] == f"{missing}: no such file"
    assert main(["validate", "-q", str(good)]) == 0


@pytest.mark.usefixtures("fake_registries")
@pytest.mark.parametrize("args,expect", [
    (["--set", "kernel.h"], "expected KEY=VALUE"),
    (["--set", "scene.name=chanel"], "unknown scene 'chanel'; registered: channel"),
])
def test_validate_bad_override(tmp_path, capsys, args, expect):
    path = write(tmp_path, GOOD, "good.yaml")
    assert main(["validate", str(path), *args]) == 2
    (msg,) = assert_user_errors(capsys.readouterr().err)
    assert expect in msg


@pytest.mark.usefixtures("fake_registries")
def test_validate_yaml_syntax_error(tmp_path, capsys):
    path = write(tmp_path, "scene:\n  name: channel\nkernel: m4: x\n", "syntax.yaml")
    assert main(["validate", str(path)]) == 2
    (msg,) = assert_user_errors(capsys.readouterr().err)
    assert msg.startswith(f"{path}:3:11: YAML syntax error")


def test_no_command_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main([])
    assert exc.value.code == 2
    assert "usage: sphlab" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# The installed console script


def run_sphlab(*args, cwd):
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    return subprocess.run([str(SPHLAB), *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=120)


@pytest.fixture(scope="module")
def script():
    if not SPHLAB.exists():
        pytest.skip(f"no console script at {SPHLAB} (pip install -e .)")
    return SPHLAB


def test_subprocess_plugins(script, tmp_path):
    proc = run_sphlab("plugins", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "\n  m4 " in proc.stdout
    assert "Traceback" not in proc.stderr


def test_subprocess_validate_bad_config(script, tmp_path):
    """A misspelt key, a bad value and an unknown kernel: exit 2, error lines, no traceback.

    Runs against whatever plugins are installed; the kernel family always holds m4.
    """
    path = write(tmp_path, "kernel:\n  name: m4\n  hh: 1.2\nrun:\n  snapshots: -1\n", "bad.yaml")
    proc = run_sphlab("validate", str(path), cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    msgs = assert_user_errors(proc.stderr)
    assert any(m.startswith(f"{path}:3: kernel.hh: unknown key; did you mean 'h'?") for m in msgs)
    assert any(m.startswith(f"{path}:5: run.snapshots: ") for m in msgs)
    proc = run_sphlab("validate", str(path), "--set", "kernel=m44", cwd=tmp_path)
    assert proc.returncode == 2
    msgs = assert_user_errors(proc.stderr)
    assert any("kernel.name: unknown kernel 'm44'; registered: m4" in m for m in msgs)


def test_subprocess_missing_file(script, tmp_path):
    proc = run_sphlab("validate", "nope.yaml", cwd=tmp_path)
    assert proc.returncode == 2
    assert assert_user_errors(proc.stderr, n=1) == ["nope.yaml: no such file"]
