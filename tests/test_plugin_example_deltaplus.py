"""The example distribution examples/sphlab-deltaplus (a sixth scheme from another package,
delta-plus SPH: a subclass of wcsph with a pair loop of its own), installed with pip as CI does:
listed with its parameters, small, validated from YAML beside sphlab's own plugins, and passing
its own tests. Skipped where it is not installed (`pip install -e examples/sphlab-deltaplus`;
.ci/run installs every examples/*/).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from tests.example_packages import assert_own_tests_pass, cli, installed

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sphlab-deltaplus"

DIST, pytestmark = installed("sphlab-deltaplus")


def test_plugins_lists_the_scheme_with_its_parameters():
    rc, out, _ = cli("plugins", "--json")
    assert rc == 0
    scheme = json.loads(out)["scheme"]["deltaplus"]
    assert scheme["origin"].startswith("sphlab-deltaplus 0.1.0")
    params = {p["key"]: p["default"] for p in scheme["params"]}
    assert params["shift"] == 1.0 and params["eos"] == "linear"
    assert params["dt"] == 0.02  # the base scheme's parameters come with it


def test_it_is_a_small_package_on_public_names_only():
    # the bound: at most 250 lines of Python outside its tests, and no private sphlab
    # name imported or called (an interface a plugin lacks is sphlab's to add)
    sources = sorted((EXAMPLE / "src").rglob("*.py"))
    assert sum(len(p.read_text().splitlines()) for p in sources) <= 250
    for path in sources:
        text = path.read_text()
        assert not re.search(r"from sphlab[\w.]* import [^\n]*\b_\w", text), path
        assert not re.search(r"\b(st|state|self|k|p)\._(?!_)\w", text), path


def test_its_configs_and_study_validate():
    for config in sorted((EXAMPLE / "configs").glob("*.yaml")):
        rc, _, err = cli("validate", config)
        assert rc == 0, err
    rc, out, err = cli("study", EXAMPLE / "studies" / "common_dt.yaml", "--dry-run",
                       "--out", EXAMPLE / "no-such-results")
    assert rc == 0, err
    assert "8 runs" in out


def test_its_own_tests_pass():
    """The package's tests (sphlab.testing.check_scheme, a brute-force shift, WCSPH's bits
    without the shift, its two flows shortened), as its author runs them."""
    assert_own_tests_pass(EXAMPLE)
