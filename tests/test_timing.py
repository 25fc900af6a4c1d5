"""The cost axis without compilation: a run's loop time is the same whether its compiled code
came from a cold or a warm cache, and every part of the wall time is accounted for."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

CONFIG = {
    "scene": {"name": "rayleigh", "length": 8.0, "height": 12.0, "fit_from": 5.0},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 4,
               "correction": 1.6, "relax_steps": 20},
    "viscosity": {"name": "morris", "nu": 0.15},
    "run": {"t_end": 200.0, "sample_every": 10.0, "snapshots": 0, "figures": False,
            "monitor": {"max_noise": 0.2}},
}


def _run(config: Path, out: Path, env: dict) -> dict:
    proc = subprocess.run([sys.executable, "-m", "sphlab.cli", "run", str(config), "--out",
                           str(out), "--no-progress"], capture_output=True, text=True, env=env,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "metrics.json").read_text())


def test_loop_time_does_not_depend_on_the_compile_cache(tmp_path):
    """800 steps, first with empty private caches (everything compiles), then with the caches
    the first run wrote. The compilation lands in compile_time_s and setup_time_s, never in
    loop_time_s (the cost the speed charts use): the two loop times agree within 20 %."""
    config = tmp_path / "rayleigh.yaml"
    config.write_text(yaml.safe_dump(CONFIG))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"),
           "SPHLAB_CACHE_DIR": str(tmp_path / "sphlab")}
    cold = _run(config, tmp_path / "cold", env)
    warm = _run(config, tmp_path / "warm", env)
    for m in (cold, warm):
        assert m["status"] == "ok", m["status_reason"]
        parts = m["setup_time_s"] + m["compile_time_s"] + m["relax_time_s"] + m["loop_time_s"]
        assert abs(parts - m["wall_time_s"]) < 1e-6 * m["wall_time_s"]
        assert m["particle_steps_per_s"] * m["loop_time_s"] == \
            pytest.approx(m["n_particles"] * m["n_steps"], rel=1e-9)
    assert cold["wall_time_s"] > warm["wall_time_s"] + 2.0  # the cold run did compile
    assert abs(cold["loop_time_s"] / warm["loop_time_s"] - 1.0) < 0.2, (
        cold["loop_time_s"], warm["loop_time_s"])

