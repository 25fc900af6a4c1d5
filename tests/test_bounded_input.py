"""Inputs that would hang, exhaust or lose (issue 17): each is one `error:` line naming the file
(and line, where there is one), exit 2, within seconds, with nothing written.

The commands run as real processes (the time includes Python's start and sphlab's imports). The
time bounded is the command's CPU time (user + system, its children included): the work it
does before it refuses, which a machine busy with other work does not inflate as it does the
wall clock (5.6-6.4 s of wall clock for 2-3 s of work in a CI run beside two simulations). The
permission cases run with every capability dropped when the tests run as root (for whom
permission bits do not otherwise apply): the same user, so the checkout stays reachable
wherever it was cloned, a 0700 home included.
"""

from __future__ import annotations

import functools
import os
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml

from sphlab.config import load_yaml, parse_override, validate
from sphlab.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
SPHLAB = Path(sys.executable).with_name("sphlab")
LIMIT_S = 5.0  # at least; twice the CPU of a valid config's validation where that is more
# util-linux's setpriv with empty bounding and inheritable sets: root keeps its uid (and so its
# way into the checkout) but loses CAP_DAC_OVERRIDE, so permission bits apply to it as to a user
DROP_CAPABILITIES = ([shutil.which("setpriv") or "setpriv", "--bounding-set=-all",
                      "--inh-caps=-all"] if os.geteuid() == 0 else [])


def sphlab(*args, cwd=None, unprivileged=False, timeout=60) -> tuple[int, str, float]:
    limit_s()  # the valid baseline first: it also loads (or compiles) what the refusals load
    return _timed(*args, cwd=cwd, unprivileged=unprivileged, timeout=timeout)


def _timed(*args, cwd=None, unprivileged=False, timeout=60) -> tuple[int, str, float]:
    env = dict(os.environ, SPHLAB_KEEP_CACHE="1")
    prefix = DROP_CAPABILITIES if unprivileged else []
    t0 = _children_cpu()
    proc = subprocess.run([*prefix, str(SPHLAB), *map(str, args)], capture_output=True,
                          text=True, cwd=cwd or ROOT, env=env, timeout=timeout)
    return proc.returncode, proc.stderr, _children_cpu() - t0


def _children_cpu() -> float:
    """CPU seconds of every waited-for child process so far (user + system)."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


@functools.cache
def limit_s() -> float:
    """The CPU a refusal may take: twice what a valid study's whole validation takes on this
    machine (sphlab's start with cold bytecode, a first numba cache load, every run of
    studies/quick.yaml assembled: more than any refusal needs), never under LIMIT_S. It runs
    before the first refusal of each test process, so that none pays a first compile."""
    with tempfile.TemporaryDirectory() as tmp:
        rc, err, seconds = _timed("study", ROOT / "studies" / "quick.yaml", "--dry-run",
                                  "--out", Path(tmp) / "dry")
    assert rc == 0, err
    return max(LIMIT_S, 2.0 * seconds)


def one_error(rc, err, seconds) -> str:
    assert rc == 2, err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert len(lines[0]) < 400, lines[0]  # no repr of an unbounded value
    assert seconds < limit_s(), f"{seconds:.1f} s (bound {limit_s():.1f} s): {err}"
    return lines[0]


def bomb(levels=9, width=10) -> str:
    lines = ["l0: &l0 [" + ", ".join(["x"] * width) + "]"]
    for i in range(1, levels + 1):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


def listing(path: Path) -> list[str]:
    return sorted(str(p.relative_to(path)) for p in path.rglob("*")) if path.exists() else []


# ---------------------------------------------------------------------------------------------
# bounded parsing


def _as_value(tmp_path):
    # the bomb's anchors live under a key the schema refuses, but the bomb is used as a value
    text = "scene:\n  name: rayleigh\n  dx: *l9\n"
    return "x_bombs:\n" + "".join("  " + line + "\n" for line in bomb().splitlines()) + text


def _nested(tmp_path):
    lines = ["m0: &m0 {a: 1, b: 2, c: 3, d: 4, e: 5, f: 6, g: 7, h: 8, i: 9, j: 10}"]
    for i in range(1, 10):
        lines.append(f"m{i}: &m{i} {{" + ", ".join(f"k{j}: *m{i - 1}" for j in range(10)) + "}")
    return "\n".join(lines) + "\nscene: {name: rayleigh}\n"


@pytest.mark.parametrize("make, line", [(_as_value, 6), (_nested, 5)], ids=["value", "mapping"])
def test_an_alias_bomb_in_a_config_is_refused_at_its_line(tmp_path, make, line):
    path = tmp_path / "bomb.yaml"
    path.write_text(make(tmp_path))
    msg = one_error(*sphlab("validate", path))
    assert msg.startswith(f"error: {path}:{line}:") and "expands to more than" in msg


def test_an_alias_bomb_in_a_study_file_is_refused_and_nothing_is_written(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(bomb() + "name: s\nbase: configs/rayleigh.yaml\ngrid: {kernel.h: *l9}\n")
    msg = one_error(*sphlab("study", path, "--out", tmp_path / "out"))
    # the line of the first value that passes the bound (l4: 10^5 x's)
    assert msg.startswith(f"error: {path}:5:") and "expands to more than" in msg
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, expect", [
    ("scene:\n  name: rayleigh\n  dx: " + "[" * 20000 + "]" * 20000 + "\n",
     ":3:69: nested deeper than 64 levels"),
    ("scene: {name: rayleigh}\nseed: " + "9" * 5000 + "\n", ":2:7: an integer of 5000 digits"),
    ("scene: &a\n  name: rayleigh\n  dx: *a\n", ":3:7: alias *a refers to a value that contains it"),
], ids=["deep-list", "huge-integer", "self-alias"])
def test_deep_nesting_huge_integers_and_cycles_are_refused_at_their_place(tmp_path, text, expect):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    assert expect in one_error(*sphlab("validate", path))


def test_the_bounds_leave_ordinary_yaml_alone_and_read_1e_minus_4_as_a_float(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("scene: &s {name: rayleigh, dx: 1e-1}\nx: [*s, *s]\n")
    data, lines = load_yaml(path)
    assert data["scene"]["dx"] == 0.1 and data["x"][0] is data["scene"]
    assert parse_override("kernel.f=1e-3")[1] == 0.001
    assert yaml.safe_load("1e-3") == "1e-3"  # what plain YAML 1.1 would have given


def test_a_long_value_in_a_message_is_cut_short():
    with pytest.raises(UserError) as exc:
        validate({"scene": {"name": "rayleigh", "length": ["x" * 1000] * 1000}})
    assert len(str(exc.value)) < 300 and "..." in str(exc.value)


# ---------------------------------------------------------------------------------------------
# size guards and strict values


@pytest.mark.parametrize("override, expect", [
    ("scene.dx=1e-4", "scene.dx: 0.0001 makes about 8.3e+10 particles, which need about"),
    ("scheme.dt=1e308", "scheme.dt: 1e+308 is longer than the run (run.t_end = 250)"),
    ("run.t_end=0.01", "scheme.dt: 0.25 is longer than the run (run.t_end = 0.01)"),
    ("scheme.dt=1e-300", "steps to run.t_end = 250, more than"),
    ("run.max_particles=100", "makes about 880 particles, more than run.max_particles = 100"),
    ("scheme.iterations=true", "scheme.iterations: Input should be a valid integer (got True)"),
    ("run.figures=1", "run.figures: Input should be a valid boolean (got 1)"),
], ids=["dx-1e-4", "dt-huge", "t_end-below-dt", "dt-tiny", "max_particles", "bool-as-int",
        "int-as-bool"])
def test_a_run_too_big_or_meaningless_is_refused_before_anything_is_allocated(tmp_path, override,
                                                                             expect):
    out = tmp_path / "out"
    msg = one_error(*sphlab("run", "configs/rayleigh.yaml", "--out", out, "--set", override))
    assert expect in msg, msg
    assert not out.exists()


def test_the_particle_estimate_is_close_to_the_scene_it_estimates():
    import numpy as np

    from sphlab import limits
    from sphlab.config import load_config
    from sphlab.run import assemble

    for name, dx in [("rayleigh", 0.25), ("annulus", 0.3), ("taylor_green", 0.2)]:
        plugins = assemble(load_config(ROOT / f"configs/{name}.yaml",
                                       [f"scene.dx={dx}", f"kernel.h={min(1.0, 4 * dx):g}"]))
        n, need = limits.estimate(plugins)
        p, _, _ = plugins["scene"].build(plugins["kernel"], np.random.default_rng(0))
        assert abs(n - len(p)) < 0.1 * len(p), (name, n, len(p))
        assert need > len(p) * 8 * 10


def test_a_huge_grid_is_refused_before_it_is_expanded_unless_max_runs_allows(tmp_path):
    values = ", ".join(f"{1 + i / 1000:.4f}" for i in range(1000))
    path = tmp_path / "s.yaml"
    path.write_text(f"name: s\nbase: configs/rayleigh.yaml\n"
                    f"grid:\n  kernel.h: [{values}]\n  scene.jitter: [{values.replace('1.', '0.0')}]\n")
    out = tmp_path / "out"
    msg = one_error(*sphlab("study", path, "--out", out))
    assert "the study has 1000000 runs" in msg and "--max-runs 1000000" in msg
    assert not out.exists()
    # raised, the cap lets the grid through to validation (stopped here by an invalid value)
    small = tmp_path / "t.yaml"
    small.write_text("name: t\nbase: configs/rayleigh.yaml\ngrid: {kernel.h: [1, 1.1, 1.2], "
                     "scheme.dt: [0.5, 0.25, 1e308]}\n")
    assert "--max-runs 9" in one_error(*sphlab("study", small, "--out", out, "--max-runs", "8"))
    msg = one_error(*sphlab("study", small, "--out", out, "--max-runs", "9"))
    assert "scheme.dt: 1e+308 is longer than the run" in msg and "and 2 more run(s)" in msg
    assert not out.exists()


# ---------------------------------------------------------------------------------------------
# --out that cannot take the results


@pytest.fixture
def unprivileged():
    """A folder for permission tests, once it is checked that its modes bind the commands."""
    base = Path(tempfile.mkdtemp(prefix="sphlab-perm-"))
    try:
        if DROP_CAPABILITIES:
            locked = base / "locked"
            locked.mkdir(mode=0o555)
            probe = subprocess.run([*DROP_CAPABILITIES, "mkdir", str(locked / "x")],
                                   capture_output=True, text=True)
            if probe.returncode == 0 or not shutil.which("setpriv"):
                pytest.skip("root, and setpriv cannot drop its capabilities here: permission "
                            f"bits would not apply ({probe.stderr.strip() or 'no setpriv'})")
            locked.rmdir()
        yield base
    finally:
        for p in [base, *base.rglob("*")]:
            if p.is_dir():
                p.chmod(0o755)
        shutil.rmtree(base, ignore_errors=True)


@pytest.mark.parametrize("command", ["run", "study"])
@pytest.mark.parametrize("mode, sub", [(0o555, ""), (0o555, "new/deeper"), (0o333, "")],
                         ids=["read-only", "below-read-only", "unlistable"])
def test_an_unwritable_out_is_refused_up_front(unprivileged, command, mode, sub):
    base = unprivileged
    out_dir = base / "out"
    out_dir.mkdir()
    out_dir.chmod(mode)
    out = out_dir / sub if sub else out_dir
    target = ["configs/rayleigh.yaml"] if command == "run" else ["studies/quick.yaml"]
    msg = one_error(*sphlab(command, *target, "--out", out, unprivileged=True))
    assert f"--out {out}: cannot write there" in msg and "Permission denied" in msg
    out_dir.chmod(0o755)
    assert listing(out_dir) == []


STUDY = "name: t\ncases:\n  - name: a\n    base: c/rayleigh.yaml\n"


@pytest.mark.parametrize("command", ["run", "study", "study --dry-run"])
@pytest.mark.parametrize("what", ["file", "folder"])
def test_a_config_or_study_that_cannot_be_read_is_one_line(unprivileged, command, what):
    """Its file unreadable (mode 000) or its folder not enterable: one line, exit 2."""
    base = unprivileged
    (base / "c").mkdir()
    config = base / "c" / "rayleigh.yaml"
    shutil.copy(ROOT / "configs" / "rayleigh.yaml", config)
    (base / "s.yaml").write_text(STUDY)
    target = "c/rayleigh.yaml" if command == "run" else "s.yaml"
    locked = config if what == "file" else base / "c"
    locked.chmod(0o000)
    msg = one_error(*sphlab(*command.split(), target, "--out", base / "out", cwd=base,
                            unprivileged=True))
    assert "rayleigh.yaml" in msg and "Permission denied" in msg, msg
    locked.chmod(0o755)
    assert not (base / "out").exists()
