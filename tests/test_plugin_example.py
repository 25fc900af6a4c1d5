"""The example plugin distribution examples/sphlab-wendland, installed with pip as CI does.

It must appear in `sphlab plugins` with its distribution, run from YAML by name, and pass its
own tests (which use sphlab.testing.check_kernel). Skipped where it is not installed
(`pip install -e examples/sphlab-wendland`; .ci/run installs every examples/*/ package).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from scipy.special import erfc

from tests.example_packages import assert_own_tests_pass, cli, installed

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sphlab-wendland"

DIST, pytestmark = installed("sphlab-wendland")

ORIGIN = ("from sphlab-wendland 0.1.0 (entry point wendland_c2 = "
          "sphlab_wendland:WendlandC2Kernel)")

# Rayleigh flow on a 6 x 12 channel for 40 steps: small, but the boundary layer is resolved.
RAYLEIGH = {
    "scene": {"name": "rayleigh", "length": 6.0, "height": 12.0},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 4,
               "correction": 1.6, "relax_steps": 20},
    "kernel": {"name": "wendland_c2"},
    "viscosity": {"name": "morris", "nu": 0.15},
    "run": {"t_end": 10.0, "sample_every": 5.0, "snapshots": 0, "figures": False},
}


def test_plugins_lists_it_with_its_distribution():
    rc, out, _ = cli("plugins")
    assert rc == 0
    kernels = out.split("\nkernel:\n", 1)[1].split("\nwall_model:", 1)[0].splitlines()
    (i,) = [n for n, line in enumerate(kernels) if line.split()[:1] == ["wendland_c2"]]
    assert "Wendland C2" in kernels[i]
    assert kernels[i + 1].strip() == ORIGIN
    assert kernels[i + 2].split() == ["h:", "float", "=", "1.0", "smoothing", "length", "(a",
                                      "length,", "like", "scene.dx)"]
    rc, out, _ = cli("plugins", "--json")
    entry = json.loads(out)["kernel"]["wendland_c2"]
    assert entry["origin"] == ORIGIN[len("from "):]


def test_plugins_lists_it_in_a_fresh_process(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "sphlab.cli", "plugins"], capture_output=True,
                          text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert ORIGIN in proc.stdout


def _run(tmp_path, kernel: str) -> tuple[dict, pd.DataFrame, dict]:
    path = tmp_path / f"{kernel}.yaml"
    path.write_text(yaml.safe_dump({**RAYLEIGH, "kernel": {"name": kernel}}, sort_keys=False))
    out = tmp_path / kernel
    rc, _, err = cli("run", path, "--out", out, "--no-progress")
    assert rc == 0, err
    return (json.loads((out / "metrics.json").read_text()), pd.read_csv(out / "profiles.csv"),
            yaml.safe_load((out / "config.yaml").read_text()))


def test_a_run_uses_it_from_yaml(tmp_path):
    metrics, prof, config = _run(tmp_path, "wendland_c2")
    assert metrics["status"] == "ok", metrics["status_reason"]
    assert config["kernel"] == {"name": "wendland_c2", "h": 1.0}
    # Against Stokes' first problem, u = U erfc(y / 2 sqrt(nu t)): the tiny channel's wall
    # offset and noise keep it ~0.08 U rms (M4: 0.07); a kernel that broke the run is far off.
    last = prof[prof["t"] == prof["t"].max()]
    ref = erfc(last["y"] / (2 * np.sqrt(0.15 * last["t"])))
    assert float(np.sqrt(np.mean((last["u"] - ref) ** 2))) < 0.12
    # It really was this kernel, not the default M4: the same run with M4 differs.
    _, prof_m4, _ = _run(tmp_path, "m4")
    assert not np.array_equal(prof["u"].to_numpy(), prof_m4["u"].to_numpy())


def test_its_own_tests_pass():
    """The package's tests (sphlab.testing.check_kernel among them), as its author runs them."""
    assert_own_tests_pass(EXAMPLE, timeout=300)


def test_a_study_uses_it_from_yaml(tmp_path):
    """A study file names the third-party kernel beside the built-in one, and both run."""
    base = tmp_path / "rayleigh.yaml"
    base.write_text(yaml.safe_dump({**RAYLEIGH, "kernel": {"name": "m4"}}))
    study = tmp_path / "s.yaml"
    study.write_text(yaml.safe_dump({
        "name": "wendland_study", "base": str(base),
        "grid": {"kernel": [{"name": "m4"}, {"name": "wendland_c2"}]},
        "metrics": ["nu_eff_ratio"]}))
    out = tmp_path / "out"
    rc, _, err = cli("study", study, "--out", out, "--workers", 1, "--no-progress")
    assert rc == 0, err
    table = pd.read_csv(out / "results.csv")
    assert sorted(table["kernel.name"]) == ["m4", "wendland_c2"]
    assert set(table["status"]) == {"ok"}
    assert "wendland_c2" in (out / "report.md").read_text()
