"""Compiled plugin parameters: one specialised copy of the loops, and one compiled function in
numba's disk cache, serve every value of a plugin's parameters; a fresh process loads it from
the cache instead of compiling; and another package's template gets the same bindings."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sphlab.specialize import passes_for, plugin_functions

ROOT = Path(__file__).resolve().parents[1]

# Two values of the partial-slip wall's parameter through one State each; what numba did.
PROBE = """
import json, numpy as np
from sphlab.config import load_config
from sphlab.run import assemble
from sphlab.state import State
from sphlab_plate.walls import PartialSlipParams, PartialSlipWall

out = {"dv": []}
for keep in (0.2, 0.8):
    plugins = assemble(load_config("configs/rayleigh.yaml", ["scene.length=6", "scene.height=6"]))
    plugins["wall_model"] = PartialSlipWall(PartialSlipParams(keep=keep))
    st = State.from_plugins(plugins)
    scheme = plugins["scheme"]
    scheme.prepare(st)
    scheme.density(st, st.p.x, st.p.y)
    dv = np.zeros((2, st.nf))
    scheme.correct(st, st.p.x, st.p.y, 1.0, dv[0], dv[1])
    out["dv"].append(float(np.abs(dv[0]).sum()))
    out.setdefault("modules", []).append(st.passes.pressure_pass.__module__)
fn = st.passes.pressure_pass
out["signatures"] = len(fn.signatures)
out["hits"] = sum(fn.stats.cache_hits.values())
out["misses"] = sum(fn.stats.cache_misses.values())
print(json.dumps(out))
"""


def _probe() -> dict:
    proc = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_one_compiled_loop_serves_every_parameter_value_and_the_disk_cache_hits():
    """In the suite's own caches, which the example's tests share: the first probe compiles
    or loads (whichever test came first), the second must load."""
    pytest.importorskip("sphlab_plate", reason="the wall model with a parameter: "
                        "pip install -e examples/sphlab-plate")
    first = _probe()
    # both values ran the same module and the same compiled function, with different results
    assert first["modules"][0] == first["modules"][1]
    assert first["signatures"] == 1
    assert first["dv"][0] != first["dv"][1]
    again = _probe()
    assert again["hits"] >= 1 and again["misses"] == 0  # a new process loads, never compiles
    assert again["dv"] == first["dv"] and again["modules"] == first["modules"]


TEMPLATE = '''
import numba as nb

# --- plugin bindings
# --- end of plugin bindings


@nb.njit(cache=True)
def projected_sum(cx, cy, nx, ny, prm):
    """Another package's loop over the wall model it is given."""
    sx = 0.0
    sy = 0.0
    for i in range(cx.size):
        px, py = project(cx[i], cy[i], nx[i], ny[i], prm)
        sx += px
        sy += py
    return sx, sy
'''


def test_another_package_can_ship_a_template(tmp_path, monkeypatch):
    """passes_for binds the run's plugin functions into any template with the marked block."""
    from sphlab.registry import registry

    monkeypatch.setenv("SPHLAB_CACHE_DIR", str(tmp_path / "cache"))
    template = tmp_path / "my_loops.py"
    template.write_text(TEMPLATE)
    fns = plugin_functions(registry("kernel").get("m4")(), registry("wall_model").get("normal_only")(),
                           registry("viscosity").get("morris")())
    loops = passes_for(template, **fns)
    c = np.array([[1.0, 2.0], [3.0, -1.0]])
    n = np.array([[0.0, 1.0], [1.0, 0.0]])
    assert loops.projected_sum(c[:, 0], c[:, 1], n[:, 0], n[:, 1], ()) == (3.0, 2.0)
    assert passes_for(template, **fns) is loops  # one module per binding
    bad = tmp_path / "no_block.py"
    bad.write_text("x = 1\n")
    with pytest.raises(Exception, match="no '# --- plugin bindings'"):
        passes_for(bad, **fns)


def test_a_template_binds_only_the_plugin_functions_it_names(tmp_path, monkeypatch):
    """A template that never calls the viscosity operator's ``pair`` gets one copy for every
    operator; the engine's viscous loops get one per operator, its other loops one for all."""
    from sphlab.registry import registry
    from sphlab.specialize import engine_passes

    monkeypatch.setenv("SPHLAB_CACHE_DIR", str(tmp_path / "cache"))
    template = tmp_path / "my_loops.py"
    template.write_text(TEMPLATE)
    kernel, wall = registry("kernel").get("m4")(), registry("wall_model").get("normal_only")()
    morris, none = registry("viscosity").get("morris")(), registry("viscosity").get("none")()
    loops = passes_for(template, **plugin_functions(kernel, wall, morris))
    assert passes_for(template, **plugin_functions(kernel, wall, none)) is loops
    # a name only assigned is no use of the operator; a read in a nested function is one
    shadow, nested = tmp_path / "shadow.py", tmp_path / "nested.py"
    shadow.write_text(TEMPLATE + "\n\ndef local():\n    pair = 1.0\n    return 0.0\n")
    nested.write_text(TEMPLATE + "\n\ndef outer():\n    def inner(f=pair):\n        return f\n"
                      "    return inner\n")
    assert "pair" not in vars(passes_for(shadow, **plugin_functions(kernel, wall, morris)))
    assert vars(passes_for(nested, **plugin_functions(kernel, wall, morris)))["pair"] is morris.pair
    assert "pair" not in vars(loops) and vars(loops)["project"] is wall.project
    a, b = engine_passes(kernel, wall, morris), engine_passes(kernel, wall, none)
    assert a.pressure_pass is b.pressure_pass and a.corrector_iterations is b.corrector_iterations
    assert a.viscosity_pass is not b.viscosity_pass and a.moment_pass is not b.moment_pass
    assert engine_passes(kernel, wall, morris) is a
    # a full wall is another binding of the loops that project, the viscous ones included
    full = engine_passes(kernel, registry("wall_model").get("full")(), morris)
    assert full.pressure_pass is not a.pressure_pass and full.viscosity_pass is not a.viscosity_pass


def test_a_plugin_function_that_is_not_compiled_is_refused():
    from sphlab.errors import PluginError

    with pytest.raises(PluginError, match="not numba-compiled"):
        passes_for(project=lambda cx, cy, nx, ny, prm: (cx, cy))


def test_every_pass_writes_every_row_with_any_number_of_threads():
    """The passes read their inputs from tuples and write to separate arrays (numba may lose
    writes through arrays unpacked from a tuple in a parallel loop, numba issue 5872): every
    output row is written, and one thread and two give the same bits."""
    import numba

    from sphlab.config import load_config
    from sphlab.run import assemble
    from sphlab.state import State

    plugins = assemble(load_config(ROOT / "configs/rayleigh_elliptic.yaml",
                                   ["scene.length=8", "scene.height=8"]))
    st = State.from_plugins(plugins, rng=np.random.default_rng(4))
    st.p.theta[:] = np.random.default_rng(5).uniform(0, np.pi, len(st.p))
    st.update_tensor(force=True)
    st.p.vx[:] = np.random.default_rng(6).normal(0, 0.1, len(st.p))
    p, nf, n, P = st.p, st.nf, len(st.p), st.passes

    def outputs():
        rho, pt = np.full(n, np.nan), np.zeros(n)
        out = {k: np.full(nf, np.nan) for k in ("px", "py", "vx", "vy", "drho")}
        ghost = np.full(n, np.nan), np.full(n, np.nan)
        P.density_pass(st.kernel.shape(0.0), st.kern, st.nl.rows, p.x, p.y, st.period, p.m, n, rho)
        P.homogenisation_pressure(rho, 1.0, pt, n)
        P.pressure_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, pt, nf, 1.0, True,
                        st.wall_prm, out["px"], out["py"])
        P.viscosity_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.vx, p.vy, rho, nf,
                         True, st.visc_prm, out["vx"], out["vy"])
        P.continuity_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.vx, p.vy, rho, nf,
                          0.1, 0.01, st.wall_prm, out["drho"])
        P.ghost_velocity_pass(st.kern, st.nl.rows, p.x, p.y, st.period, p.vx, p.vy, nf, n, *ghost)
        return {"rho": rho, **out, "gvx": ghost[0][nf:], "gvy": ghost[1][nf:]}

    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = outputs()
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = outputs()
    finally:
        numba.set_num_threads(before)
    for key, values in one.items():
        assert np.isfinite(values).all(), f"{key}: rows left unwritten"
        assert np.array_equal(values, two[key]), f"{key}: threads changed the bits"
    assert np.abs(one["px"]).max() > 0 and np.abs(one["vx"]).max() > 0  # real sums
