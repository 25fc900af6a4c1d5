"""The cost axis without compilation: a run's loop time is the same whether its compiled code
came from a cold or a warm cache, a function first compiled late in the loop is compile time,
and every part of the wall time is accounted for. The cold and the warm run also compute the
same bits (docs/determinism.md): one cold compile serves both checks, the suite's only compile
of a whole engine into empty caches. It is the elliptic kernel with the mean-flow orientation,
whose per-particle tensors and neighbourhood averages add parallel loops of their own to the
circular kernel's."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np
import pytest
import yaml

from sphlab.config import validate
from sphlab.registry import registries
from sphlab.run import simulate

CONFIG = {
    "scene": {"name": "rayleigh", "length": 8.0, "height": 12.0, "fit_from": 5.0},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 4,
               "correction": 1.6, "relax_steps": 20},
    "viscosity": {"name": "morris", "nu": 0.15},
    "run": {"t_end": 200.0, "sample_every": 10.0, "snapshots": 0, "figures": False,
            "monitor": {"max_noise": 0.2}},
}
# f = 0.3: at the paper's 0.6 this tiny channel turns noisy within a few steps
ELLIPTIC = {**CONFIG, "kernel": {"name": "elliptic", "f": 0.3},
            "viscosity": {"name": "transformed", "nu": 0.15}, "orientation": {"name": "mean_flow"},
            "run": {**CONFIG["run"], "snapshots": 1}}


def _bits(out: Path) -> dict:
    """What a run wrote that must not depend on where its compiled code came from."""
    from sphlab.run import MACHINE_KEYS

    metrics = json.loads((out / "metrics.json").read_text())
    (snap,) = sorted((out / "snapshots").glob("*.npz"))
    with np.load(snap) as z:
        arrays = {k: z[k].tobytes() for k in z.files}
    return {"metrics": {k: v for k, v in metrics.items() if k not in {*MACHINE_KEYS, "command"}},
            **{f: (out / f).read_bytes() for f in ("profiles.csv", "timeseries.csv")},
            "snapshot": arrays}


def _run(config: Path, out: Path, env: dict) -> dict:
    proc = subprocess.run([sys.executable, "-m", "sphlab.cli", "run", str(config), "--out",
                           str(out), "--no-progress"], capture_output=True, text=True, env=env,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "metrics.json").read_text())


def test_loop_time_and_bits_do_not_depend_on_the_compile_cache(tmp_path):
    """800 steps, first with empty private caches (everything compiles), then with the caches
    the first run wrote. The compilation lands in compile_time_s and setup_time_s, never in
    loop_time_s (the cost the speed charts use); the warm run compiles nothing; and both
    compute the same bits (numba 0.68 fused multiply-adds differently in a freshly compiled
    parallel loop than in the cached one, until "contract" left FAST)."""
    config = tmp_path / "rayleigh.yaml"
    config.write_text(yaml.safe_dump(ELLIPTIC))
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
    assert any((tmp_path / "numba").rglob("*.nbi")), "the first run wrote no cache"
    cold_bits, warm_bits = _bits(tmp_path / "cold"), _bits(tmp_path / "warm")
    assert cold_bits["snapshot"].keys() == warm_bits["snapshot"].keys()
    assert cold_bits == warm_bits  # the same arithmetic
    assert cold["compilations"] > 10 and warm["compilations"] == 0  # the cache holds everything
    assert cold["compile_time_s"] > warm["compile_time_s"] + 2.0
    # The loop of 800 steps takes about 0.5 s, and a shared machine moves that by a third, so
    # this is no speed test: compilation leaking into the loop would move it by seconds (the
    # cold run compiles for ~50 s, much of it in the first steps), and a twentieth of the
    # cold run's compile time is the leak this bounds.
    assert abs(cold["loop_time_s"] - warm["loop_time_s"]) < 0.05 * cold["compile_time_s"], (
        cold["loop_time_s"], warm["loop_time_s"], cold["compile_time_s"])


def test_a_function_first_compiled_late_in_the_loop_is_compile_time(monkeypatch):
    """A step that first calls a new function at step 30 (not one of the first steps the clock
    times one by one) compiles it there: numba's compile event moves its time out of the loop.
    Measured against the same run without it, in one process (everything else compiled)."""
    cfg = validate({**CONFIG, "run": {**CONFIG["run"], "t_end": 15.0}})
    simulate(cfg)  # compile everything else
    base = simulate(cfg).metrics
    scheme = registries()["scheme"].get("density_homogenization")
    step, late = scheme.step, {}

    def step_with_late_compile(self, st, **kw):
        step(self, st, **kw)
        if st.step == 30:
            @numba.njit
            def new_function(a):  # a new function object: compiled here, never cached
                return (np.sort(np.cumsum(a)) * np.sin(a)).sum()  # seconds to compile

            t = time.perf_counter()
            new_function(np.arange(5.0))
            late["s"] = time.perf_counter() - t

    monkeypatch.setattr(scheme, "step", step_with_late_compile)
    m = simulate(cfg).metrics
    assert m["status"] == "ok" and base["status"] == "ok", m["status_reason"]
    assert base["compilations"] == 0 and m["compilations"] == 1
    assert m["compile_time_s"] - base["compile_time_s"] > 0.8 * late["s"], (m, late)
    assert m["loop_time_s"] - base["loop_time_s"] < 0.5 * late["s"], (m, base, late)
