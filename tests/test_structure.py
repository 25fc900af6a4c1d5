"""The code's shape, checked: no import cycle between sphlab's modules (a module-level import
and a deferred one inside a function count alike: both tie the two modules together), every
module importable on its own in a fresh interpreter, and the schemes' functions short enough
to read on a screen."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest


PACKAGE = Path(__file__).resolve().parents[1] / "sphlab"
TEMPLATES = {"sphlab.schemes.passes", "sphlab.schemes.viscous_passes", "sphlab.schemes.isph_loops",
             "sphlab.schemes.transport_loops", "sphlab.schemes.prelude"}  # read as text by sphlab.specialize, never imported


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The sphlab modules ``name`` imports (resolving relative imports and ``from pkg import
    module``); importing ``a.b`` imports ``a`` first, so packages count too."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
                parent = t.rpartition(".")[0]
                while parent:  # importing a.b.c runs a/__init__ and a/b/__init__ first
                    if parent in known and parent != name:
                        out.add(parent)
                    parent = parent.rpartition(".")[0]
    return out


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 5000))
    for v in graph:
        if v not in index:
            visit(v)
    return comps


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    known = set(mods)
    # a package's __init__ importing its own submodules is how a package presents itself,
    # not a cycle: the edge from a submodule to its parent package is dropped
    graph = {}
    for name, path in mods.items():
        deps = _imports(name, path, known)
        graph[name] = {d for d in deps if not name.startswith(d + ".")}
    return graph


def test_the_import_graph_finds_a_planted_cycle(tmp_path):
    """The checker itself: a two-module cycle through a deferred import is found."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_between_sphlab_modules():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


# One interpreter that has the third-party libraries loaded but no sphlab module, forked once
# per module: each child imports one sphlab module into a process that has none of the others.
ISOLATED = """
import os, sys, traceback
import numpy, numba, scipy, pandas, pydantic, yaml, matplotlib
assert not [m for m in sys.modules if m.split(".")[0] == "sphlab"]
failed = []
for name in sys.argv[1:]:
    pid = os.fork()
    if pid == 0:
        try:
            __import__(name)
        except BaseException:
            traceback.print_exc()
            os._exit(1)
        os._exit(0)
    if os.waitpid(pid, 0)[1] != 0:
        failed.append(name)
print("FAILED", *failed)
sys.exit(1 if failed else 0)
"""


def test_every_module_imports_on_its_own():
    modules = sorted(set(_modules()) - TEMPLATES)
    proc = subprocess.run([sys.executable, "-c", ISOLATED, *modules], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-500:] + proc.stderr[-3000:]
    assert proc.stdout.strip() == "FAILED"


@pytest.mark.parametrize("module", sorted(TEMPLATES))
def test_the_loop_templates_refuse_to_be_imported(module):
    proc = subprocess.run([sys.executable, "-c", f"import {module}"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "ImportError" in proc.stderr and "template" in proc.stderr


def test_one_pair_geometry_in_the_package():
    # the templates share the prelude's; a copy in a template would drift from it
    defs = [path for path in PACKAGE.rglob("*.py")
            if "def pair_geometry(" in path.read_text()]
    assert [p.name for p in defs] == ["prelude.py"], defs


# Loops over a row that are not sums: they store a value per pair (a gather cannot), with why.
STORES_PER_PAIR = {
    "_gradient_row": "the corrector's stored pair gradients, read again by the correction",
    "ppe_matrix": "the PPE matrix's entries, one per pair, in CSR order",
}


def _templates():
    roots = [PACKAGE, *sorted((PACKAGE.parent / "examples").glob("*/src"))]
    return [p for root in roots for p in sorted(root.rglob("*.py"))
            if "# --- plugin bindings" in p.read_text() and p.name != "specialize.py"]


def test_no_template_splits_a_row_into_fluid_and_wall_by_hand():
    # every pair sum of every template (sphlab's and the example packages') goes through the
    # engine's gather, which alone reads where a row's wall neighbours start
    found = []
    templates = _templates()
    assert {p.name for p in templates} >= {"passes.py", "viscous_passes.py", "isph_loops.py",
                                           "transport_loops.py", "shift_loops.py"}
    for path in templates:
        for fn in ast.walk(ast.parse(path.read_text())):
            if not isinstance(fn, ast.FunctionDef):
                continue
            for node in ast.walk(fn):
                reads_first = (isinstance(node, ast.Name) and node.id == "first") or (
                    isinstance(node, ast.Attribute) and node.attr == "first")
                loops_a_row = (isinstance(node, ast.For) and isinstance(node.iter, ast.Call)
                               and "counts" in ast.unparse(node.iter))
                if reads_first or (loops_a_row and fn.name not in STORES_PER_PAIR):
                    found.append(f"{path.name}:{node.lineno} in {fn.name}")
    assert not found, found


MAX_LINES = 60


def test_the_schemes_functions_fit_on_a_screen():
    long = []
    for path in sorted((PACKAGE / "schemes").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_LINES:
                    long.append(f"{path.name}:{node.lineno} {node.name} ({n} lines)")
    assert not long, f"functions over {MAX_LINES} lines: {long}"
