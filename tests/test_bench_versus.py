"""`sphlab bench --versus`: the two installs take turns on the same config file, each run is
the asked number of steps at the config's dt with no sample in between on one thread, and the
ratio and its verdict follow from the timings. Two stand-in installs (scripts that answer as
`python -c` does) report known step times, so nothing here compiles.
"""

from __future__ import annotations

import json
import stat
import sys
from pathlib import Path

import pytest

import sphlab
from sphlab import bench_versus
from sphlab.errors import UserError

FAKE = '''#!{python}
import json, os, sys
from pathlib import Path
code, args = sys.argv[2], sys.argv[3:]
if "folder('configs')" in code:
    print("{version}"); print("{configs}"); print("{source}"); sys.exit(0)
if "{fail}" == "crash":
    print("Traceback ...", file=sys.stderr); print("ValueError: broken", file=sys.stderr)
    sys.exit(1)
if "{fail}" == "refused":
    print("error: c.yaml:3: scheme.position_update: unknown key", file=sys.stderr)
    sys.exit(2)
sets = dict(a.split("=", 1) for a in args if "=" in a)
out = Path(args[args.index("--out") + 1])
with open("{log}", "a") as f:
    f.write(json.dumps(["{version}", args[1], sets, os.environ["NUMBA_NUM_THREADS"]]) + "\\n")
steps = round(float(sets["run.t_end"]) / 0.25)
(out / "metrics.json").write_text(json.dumps(
    {{"status": "{status}", "status_reason": "blew up", "loop_time_s": steps * {step_s},
      "n_steps": steps}}))
sys.exit(1 if "{status}" == "failed" else 0)
'''


def fake(tmp_path, version, step_s, fail="", source=None, status="ok"):
    path = tmp_path / f"python-{version}"
    path.write_text(FAKE.format(python=sys.executable, version=version, step_s=step_s,
                                configs=tmp_path / "configs", log=tmp_path / "log",
                                fail=fail, source=source or tmp_path / "sphlab/__init__.py",
                                status=status))
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return str(path)


@pytest.fixture
def configs(tmp_path):
    (tmp_path / "configs").mkdir()
    for case in ("rayleigh", "taylor_green"):
        (tmp_path / "configs" / f"{case}.yaml").write_text(
            f"scene:\n  name: {case}\nscheme:\n  name: wcsph\n  dt: 0.25\n")
    return tmp_path / "configs"


def log(tmp_path):
    return [json.loads(line) for line in (tmp_path / "log").read_text().splitlines()]


def test_the_installs_take_turns_on_one_file_for_the_asked_steps(tmp_path, configs):
    old, new = fake(tmp_path, "0.7.0", 0.004), fake(tmp_path, "0.8.0", 0.005)
    assert bench_versus.describe(old) == ("0.7.0", configs)
    rows = bench_versus.compare(old, ["rayleigh", "taylor_green", "absent"], steps=40,
                                repeats=3, configs=configs, progress=lambda s: None, here=new)
    calls = log(tmp_path)
    assert len(calls) == 2 * 2 + 3 * 2 * 2      # one untimed run each, then 3 rounds
    assert {c[1] for c in calls} == {str(configs / "rayleigh.yaml"),
                                     str(configs / "taylor_green.yaml")}
    steps = {"run.t_end": "10.0", "run.sample_every": "10.0"}
    for version, config, sets, _ in calls:  # the newer's glass start set back to the lattice
        start = {"scene.start": "lattice"} if version == "0.8.0" and "taylor" in config else {}
        assert sets == steps | start
    assert all(c[3] == "1" for c in calls)
    timed = [c[0] for c in calls[4:] if c[1].endswith("rayleigh.yaml")]
    assert timed == ["0.8.0", "0.7.0", "0.7.0", "0.8.0", "0.8.0", "0.7.0"]
    assert [r["case"] for r in rows] == ["rayleigh", "taylor_green", "absent"]
    assert rows.pop()["left_out"] == "not shipped by the other install"
    for r in rows:
        assert r["here_s"] == pytest.approx(0.005) and r["there_s"] == pytest.approx(0.004)
        assert r["ratio"] == pytest.approx(1.25) and r["interval"] == pytest.approx([1.25, 1.25])
        assert r["no_slower"] is False


def test_slower_only_when_the_paired_ratios_whole_interval_is_above_1():
    """Pairs (here, there) of one round: ratios 1.05, 1.1, 1.0, 1.2 (median 1.075, IQR 0.0875,
    notch +-1.58 x 0.0875 / 2): the interval 1.006-1.144 lies above 1."""
    r = bench_versus.summary("c", here=[1.05, 1.1, 2.0, 1.2], there=[1.0, 1.0, 2.0, 1.0])
    assert r["ratio"] == pytest.approx(1.075)
    assert r["interval"] == pytest.approx([1.075 - 0.0691, 1.075 + 0.0691], abs=1e-4)
    assert r["no_slower"] is False
    noisy = bench_versus.summary("c", [1.3, 0.8, 1.2, 0.9], [1.0, 1.0, 1.0, 1.0])
    assert noisy["ratio"] == pytest.approx(1.05) and noisy["no_slower"] is True
    slow_drift = bench_versus.summary("c", [1.1, 2.2, 3.3], [1.0, 2.0, 3.0])  # pairs, not pools
    assert slow_drift["interval"] == pytest.approx([1.1, 1.1]) and not slow_drift["no_slower"]


@pytest.mark.parametrize("status, fail, why", [
    ("unstable", "", "unstable: blew up"),
    ("failed", "", "failed: blew up"),  # sphlab exits 1 but writes its metrics
    ("ok", "refused", "refused: error: c.yaml:3: scheme.position_update: unknown key")])
def test_a_run_that_does_not_end_ok_leaves_its_case_out_with_the_reason(
        tmp_path, configs, status, fail, why):
    old = fake(tmp_path, "0.7.0", 0.004)
    new = fake(tmp_path, "0.8.0", 0.005, status=status, fail=fail)
    (row,) = bench_versus.compare(old, ["rayleigh"], 10, 2, configs, lambda s: None, here=new)
    assert row == {"case": "rayleigh", "left_out": why}
    assert len(log(tmp_path)) == (1 if fail else 2)  # nothing timed
    r = bench_versus.summary("c", [float("nan"), 1.1, 1.2], [1.0, 1.0, 1.0])
    assert r["pairs"] == 2 and r["here_all_s"][0] is None and r["ratio"] == pytest.approx(1.15)
    assert "left_out" in bench_versus.summary("c", [float("nan")] * 2, [1.0, 1.0])


def test_a_config_without_a_dt_is_left_out_and_versions_read_or_refused(tmp_path, configs):
    (configs / "rayleigh.yaml").write_text("scene: {name: rayleigh}\nscheme: {name: wcsph}\n")
    old, new = fake(tmp_path, "0.7.0", 0.004), fake(tmp_path, "0.8.0", 0.005)
    (row,) = bench_versus.compare(old, ["rayleigh"], 10, 2, configs, lambda s: None, here=new)
    assert row == {"case": "rayleigh", "left_out": "no scheme.dt in its config"}
    assert [bench_versus.release(v) for v in ("0.8.0rc1", "v0.10.2", "1.2")] == \
        [(0, 8), (0, 10), (1, 2)]
    with pytest.raises(UserError, match="cannot read the version 'dev'"):
        bench_versus.release("dev")


def test_a_relative_python_is_taken_from_where_the_user_stands(tmp_path, configs, monkeypatch):
    old = Path(fake(tmp_path, "0.7.0", 0.004))
    seen = {}

    def compare(python, *args, **kwargs):
        seen["python"] = python
        return []

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(bench_versus, "compare", compare)
    assert bench_versus.versus_main(f"./{old.name}", True, None) == 0
    assert seen["python"] == str(old)


def test_a_failing_run_or_a_python_without_sphlab_is_one_line(tmp_path, configs):
    broken = fake(tmp_path, "0.7.0", 0.004, fail="crash")
    with pytest.raises(UserError, match=r"rayleigh.yaml failed: ValueError: broken$"):
        bench_versus.compare(broken, ["rayleigh"], 10, 1, configs, lambda s: None,
                             here=broken)
    with pytest.raises(UserError, match="no sphlab to compare with there"):
        bench_versus.describe(_python_without_sphlab(tmp_path))
    with pytest.raises(UserError, match="cannot run it"):
        bench_versus.describe(str(tmp_path / "no-such-python"))
    itself = fake(tmp_path, "0.8.0", 0.004, source=sphlab.__file__)
    with pytest.raises(UserError, match="its sphlab is this one"):
        bench_versus.describe(itself)


def _python_without_sphlab(tmp_path):
    path = tmp_path / "bare-python"
    path.write_text(f"#!/bin/sh\nexec {sys.executable} -I -S \"$@\"\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return str(path)


def test_a_changed_default_is_set_back_in_the_newer_install_unless_the_config_gives_it(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text("scene:\n  name: taylor_green\nscheme:\n  name: projection_isph\n"
                      "  dt: 0.1\n  gradient: difference\n")
    newer = bench_versus.run_args(config, 50, (0, 8))
    assert newer == ["run", str(config), "--set", "run.t_end=5.0", "--set",
                     "run.sample_every=5.0", "--set", "scene.start=lattice",
                     "--set", "scheme.position_update=euler"]
    assert bench_versus.run_args(config, 50, (0, 7)) == newer[:6]
    assert bench_versus.release("0.10.1") == (0, 10) > (0, 8)
