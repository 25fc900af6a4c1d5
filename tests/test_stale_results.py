"""Results that must never be reused or lost (issue 17): a run id that changes with the code of
every plugin a run uses, sample times that are exactly k dt, and the temporary files of a killed
writer removed at the next start.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.run import simulate

ROOT = Path(__file__).resolve().parents[1]
SPHLAB = Path(sys.executable).with_name("sphlab")
TINY = ["scene.length=6", "scene.height=8", "scheme.iterations=1", "scheme.relax_steps=2",
        "run.snapshots=0", "run.figures=false"]


# ---------------------------------------------------------------------------------------------
# run ids and plugin code


@pytest.fixture
def copied_plugin(tmp_path):
    """examples/sphlab-plate's scene copied as another distribution, ``platecopy`` (plugin
    ``platecopy_plate``), importable through PYTHONPATH with its own dist-info: what pip would
    install, without touching this environment. A scene, not a kernel: its runs bind sphlab's
    own compiled loops (a copied kernel would compile a whole engine for this test alone), and
    a run id follows a scene's code as it follows any plugin's."""
    src = tmp_path / "site"
    pkg = src / "platecopy"
    shutil.copytree(ROOT / "examples/sphlab-plate/src/sphlab_plate", pkg,
                    ignore=shutil.ignore_patterns("__pycache__"))
    for f in pkg.glob("*.py"):
        f.write_text(f.read_text().replace('"stopped_plate"', '"platecopy_plate"'))
    info = src / "platecopy-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: platecopy\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[sphlab.scenes]\nplatecopy_plate = platecopy:StoppedPlate\n")
    return src


def _study(tmp_path: Path, scene: str) -> Path:
    path = tmp_path / f"s_{scene}.yaml"
    path.write_text(textwrap.dedent(f"""
        name: s_{scene}
        base: {ROOT}/configs/rayleigh.yaml
        figures: {{}}
        set: {{scene.name: {scene}, scene.length: 6, scene.height: 8, scheme.iterations: 1,
               scheme.relax_steps: 2, run.t_end: 0.5, run.snapshots: 0, run.figures: false}}
    """))
    return path


def _run_study(study: Path, out: Path, site: Path) -> tuple[int, int]:
    """(runs done already, runs run now) of `sphlab study` with the copied plugin installed."""
    env = dict(os.environ, PYTHONPATH=str(site))
    proc = subprocess.run([str(SPHLAB), "study", str(study), "--out", str(out), "--no-progress",
                           "--workers", "1"], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    m = re.search(r"(\d+) done already, (\d+) to run", proc.stderr)
    return int(m.group(1)), int(m.group(2))


def _dry_run(study: Path, out: Path, site: Path) -> tuple[int, int]:
    """(runs done, runs that would run) by `sphlab study --dry-run`: the decision a real run
    acts on, without compiling the edited plugin again."""
    env = dict(os.environ, PYTHONPATH=str(site))
    proc = subprocess.run([str(SPHLAB), "study", str(study), "--out", str(out), "--dry-run"],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    m = re.search(r": (\d+) done, (\d+) would run", proc.stdout + proc.stderr)
    return int(m.group(1)), int(m.group(2))


def test_editing_a_plugins_source_reruns_only_the_runs_that_use_it(tmp_path, copied_plugin):
    ours, other = _study(tmp_path, "platecopy_plate"), _study(tmp_path, "rayleigh")
    a, b = tmp_path / "a", tmp_path / "b"
    assert _run_study(ours, a, copied_plugin) == (0, 1)
    assert _run_study(other, b, copied_plugin) == (0, 1)
    assert _run_study(ours, a, copied_plugin) == (1, 0)  # nothing changed: reused
    first = sorted(p.name for p in (a / "runs").iterdir())

    scene = copied_plugin / "platecopy" / "scene.py"
    scene.write_text(scene.read_text() + "\n# an edit: the code is not the code that ran\n")
    assert _dry_run(ours, a, copied_plugin) == (0, 1)
    assert _dry_run(other, b, copied_plugin) == (1, 0)  # rayleigh is sphlab's: its run stays
    assert sorted(p.name for p in (a / "runs").iterdir()) == first

    scene.write_text(scene.read_text().replace("\n# an edit: the code is not the code that ran\n", ""))
    assert _dry_run(ours, a, copied_plugin) == (1, 0)  # the edit undone: the old run again
    meta = copied_plugin / "platecopy-0.1.0.dist-info" / "METADATA"
    meta.write_text(meta.read_text().replace("Version: 0.1.0", "Version: 0.1.1"))
    assert _dry_run(ours, a, copied_plugin) == (0, 1)  # a new version: a new run


def test_the_run_id_names_sphlab_and_each_plugin_distribution():
    from sphlab.config import to_dict
    from sphlab.study.store import code_versions

    code = code_versions(to_dict(load_config(ROOT / "configs/rayleigh.yaml",
                                             ["kernel.name=wendland_c2"])))
    assert set(code) == {"sphlab", "sphlab-wendland"}
    assert re.fullmatch(r"0\.1\.0 [0-9a-f]{16}", code["sphlab-wendland"])


# ---------------------------------------------------------------------------------------------
# time as k dt


def test_sample_times_are_k_dt_exactly_at_dt_0_02():
    # WCSPH, whose default dt is 0.02 (where the drift was seen), on a tiny, noisy channel
    tiny = [s for s in TINY if not s.startswith("scheme.iterations")]
    cfg = load_config(ROOT / "configs/rayleigh_wcsph.yaml",
                      tiny + ["scheme.dt=0.02", "run.t_end=25.5", "run.sample_every=0.5",
                              "scene.fit_from=25", "run.monitor.max_noise=1"])
    res = simulate(cfg)
    t = np.array([row["t"] for row in res.timeseries])
    steps = np.array([row["step"] for row in res.timeseries])
    assert np.array_equal(t, steps * 0.02)
    assert 25.0 in t  # summed, 1250 steps of 0.02 make 24.999999999999872
    assert sum([0.02] * 1250) != 25.0
    assert res.metrics["status"] == "ok", res.metrics["status_reason"]


# ---------------------------------------------------------------------------------------------
# temporaries


def test_a_killed_writers_temporary_files_go_at_the_next_start(tmp_path):
    out = tmp_path / "run"
    args = [str(SPHLAB), "run", str(ROOT / "configs/rayleigh.yaml"), "--out", str(out),
            "--no-progress"] + [a for s in TINY + ["run.t_end=0.5", "run.snapshots=1"]
                                for a in ("--set", s)]
    assert subprocess.run(args, capture_output=True, timeout=300).returncode == 0
    # what SIGKILL during atomic_write leaves: the temporary, never the file
    planted = [out / ".metrics.json.k2j3.tmp", out / "snapshots" / ".snap_0001.npz.x8d.tmp",
               out / "figures" / ".profile.png.ab.tmp"]
    for p in planted:
        p.parent.mkdir(exist_ok=True)
        p.write_bytes(b"half")
    keep = out / "notes.tmp"  # not one of ours: no leading dot
    keep.write_text("mine")
    assert subprocess.run(args, capture_output=True, timeout=300).returncode == 0
    assert not [p for p in planted if p.exists()]
    assert keep.exists() and (out / "metrics.json").exists()


# ---------------------------------------------------------------------------------------------
# the store's lock


def test_the_lock_excludes_another_process_names_it_and_dies_with_it(tmp_path):
    import signal

    from sphlab.errors import UserError
    from sphlab.study.store import Store

    holder = subprocess.Popen([sys.executable, "-c",
                               "import sys, time\nfrom sphlab.study.store import Store\n"
                               f"with Store({str(tmp_path)!r}).lock():\n"
                               "    print('locked', flush=True); time.sleep(60)\n"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(UserError, match=rf"another study is running in this directory "
                                            rf"\(.* pid {holder.pid}\)"):
            with Store(tmp_path).lock():
                pass
    finally:
        holder.send_signal(signal.SIGKILL)  # no cleanup: the kernel releases the lock
        holder.wait()
    with Store(tmp_path).lock():  # the lock file is still there, and means nothing
        assert (tmp_path / ".lock").exists()


def test_a_real_writers_temporary_is_recognised_and_cleaned(tmp_path):
    """The temporaries sphlab's own writers make (atomic_path: data files, VTU, figures) are
    what clean_temporaries removes; a user's file beside them, and a finished file, stay."""
    from sphlab.files import atomic_path, is_temporary
    from sphlab.study.layout import clean_temporaries

    names = []
    for name in ("metrics.json", "snapshots/snap_0001.vtu", "figures/profile_evolution.png"):
        try:
            with atomic_path(tmp_path / name) as tmp:  # a writer killed mid-way
                tmp.write_bytes(b"half")
                names.append(tmp.name)
                shutil.copy(tmp, tmp.with_name(tmp.name + ".kept"))  # what a kill leaves
                raise KeyboardInterrupt
        except KeyboardInterrupt:
            pass
        (tmp_path / name).parent.mkdir(exist_ok=True)
    for n in names:
        assert is_temporary(n), n
    leftovers = sorted(p for p in tmp_path.rglob("*.kept"))
    for p in leftovers:  # give them the temporary's own name back
        p.rename(p.with_name(p.name.removesuffix(".kept")))
    (tmp_path / "metrics.json").write_text("{}")  # a finished file
    (tmp_path / ".notes.txt").write_text("mine")  # a user's hidden file
    assert clean_temporaries(tmp_path) == 3
    assert (tmp_path / "metrics.json").exists() and (tmp_path / ".notes.txt").exists()
    assert not [p for p in tmp_path.rglob("*") if is_temporary(p.name)]
