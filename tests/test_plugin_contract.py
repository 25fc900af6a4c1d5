"""A plugin written for another contract is refused at load, in one line naming it, its
version and what changed: a declared plugin_api other than sphlab's, or a hook whose arguments
are not its base class's (a scene written for sphlab 0.2 with set_walls(st, t) and
measure(samples, nu) used to fail every run with a TypeError deep in its traceback file)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sphlab import registry
from sphlab.errors import PluginError
from sphlab.scenes.rayleigh import Rayleigh

SPHLAB = Path(sys.executable).with_name("sphlab")


class _Dist:
    name, version = "oldscene", "0.2.0"


class _EP:
    def __init__(self, name, cls):
        self.name, self.value, self.dist, self._cls = name, f"oldscene:{cls.__name__}", _Dist, cls

    def load(self):
        return self._cls



def _group(monkeypatch, cls):
    monkeypatch.setattr(registry, "_entry_points", lambda group: [_EP(cls.name, cls)])
    return registry.load_group("sphlab.scenes", "scene")


class StaleWalls(Rayleigh):
    name = "stale_walls"

    def set_walls(self, st, t):  # sphlab 0.2's signature
        pass


class StaleMeasure(Rayleigh):
    name = "stale_measure"

    def measure(self, samples, nu):
        return {}


class Declared(Rayleigh):
    name = "declared"
    plugin_api = registry.PLUGIN_API + 1


class Fine(Rayleigh):
    """An override that takes more than it must (an optional extra) fits the contract."""
    name = "fine"

    def set_walls(self, st, t0, t1, extra=None):
        pass


@pytest.mark.parametrize("cls, words", [
    (StaleWalls, ["set_walls(self, st, t) cannot take Scene.set_walls(self, st, t0, t1)"]),
    (StaleMeasure, ["measure(self, samples, nu) cannot take Rayleigh.measure(self, run)"]),
    (Declared, [f"plugin API {registry.PLUGIN_API + 1}", "newer than"]),
])
def test_a_plugin_of_another_contract_is_refused_in_one_line(monkeypatch, cls, words):
    with pytest.raises(PluginError) as exc:
        _group(monkeypatch, cls)
    msg = str(exc.value)
    assert "\n" not in msg and "oldscene 0.2.0" in msg and cls.name in msg, msg
    assert all(w in msg for w in words), msg
    assert f"plugin API {registry.PLUGIN_API}" in msg or "newer" in msg


def test_a_scheme_whose_params_lack_the_engines_fields_is_refused_in_one_line(monkeypatch):
    """A scheme of plugin API 1 with its own Params (dt, but no relax_steps or skin): the
    engine reads those without a fallback since API 2, so the scheme is refused at load,
    naming SchemeParams and what changed; the same scheme on SchemeParams loads."""
    from pydantic import Field

    from sphlab.registry import Params
    from sphlab.schemes import SchemeParams
    from sphlab.schemes.density_homogenization import DensityHomogenization

    class OwnParams(Params):
        dt: float = Field(0.1, gt=0)

    class OldScheme(DensityHomogenization):
        name = "old_scheme"
        Params = OwnParams

    class NewParams(SchemeParams):
        dt: float = Field(0.1, gt=0)

    class NewScheme(DensityHomogenization):
        name = "new_scheme"
        Params = NewParams

    def load(cls):
        monkeypatch.setattr(registry, "_entry_points", lambda group: [_EP(cls.name, cls)])
        return registry.load_group("sphlab.schemes", "scheme")

    with pytest.raises(PluginError) as exc:
        load(OldScheme)
    msg = str(exc.value)
    assert "\n" not in msg and "oldscene 0.2.0" in msg and "old_scheme" in msg, msg
    assert "'OwnParams' do not derive from sphlab.schemes.SchemeParams" in msg, msg
    assert f"plugin API {registry.PLUGIN_API}" in msg and "relax_steps" in msg, msg
    assert load(NewScheme).names() == ["new_scheme"]
    assert NewScheme().params.relax_steps == 100 and NewScheme().skin == 0.3


def test_scheme_params_keep_their_bounds_under_a_bare_redeclaration():
    """pydantic replaces a redeclared field whole: ``dt: float = 0.1`` drops gt=0, and the
    base checks the engine's bounds again after validation."""
    from pydantic import ValidationError

    from sphlab.schemes import SchemeParams

    class Bare(SchemeParams):
        dt: float = 0.1
        skin: float = 0.2

    assert Bare().dt == 0.1
    with pytest.raises(ValidationError, match="dt must be > 0"):
        Bare(dt=-1.0)
    with pytest.raises(ValidationError, match="skin must be >= 0"):
        Bare(skin=-0.1)
    with pytest.raises(ValidationError, match="greater than 0"):  # not redeclared: its own
        Bare(rho0=0.0)


def test_a_plugin_that_fits_loads(monkeypatch):
    assert _group(monkeypatch, Fine).names() == ["fine"]


def test_every_installed_plugin_fits_the_contract():
    regs = registry.registries(reload=True)
    for reg in regs.values():
        for entry in reg.entries.values():
            registry.check_contract(entry.cls, entry.origin)


def test_the_command_refuses_a_stale_distribution_in_one_line(tmp_path):
    """As pip would install it: a dist-info with an entry point, through PYTHONPATH."""
    site = tmp_path / "site"
    (site / "oldscene").mkdir(parents=True)
    (site / "oldscene" / "__init__.py").write_text(textwrap.dedent("""
        from sphlab.scenes.rayleigh import Rayleigh

        class Old(Rayleigh):
            name = "old"

            def set_walls(self, st, t):
                pass
    """))
    info = site / "oldscene-0.2.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: oldscene\nVersion: 0.2.0\n")
    (info / "entry_points.txt").write_text("[sphlab.scenes]\nold = oldscene:Old\n")
    proc = subprocess.run([str(SPHLAB), "plugins"], capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, PYTHONPATH=str(site)))
    assert proc.returncode == 3, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "oldscene 0.2.0" in lines[0] and "set_walls" in lines[0], lines


def test_a_subclass_that_drops_its_bases_named_numbers_is_refused_in_one_line(monkeypatch):
    """A morris subclass adding a number by tuple concatenation hands its inherited compiled
    pair a plain tuple, which reads prm.nu: refused when the run is assembled, in one line
    naming the fields (a TypingError from deep in a loop, before), also when the
    concatenation sits in a parent class or a mixin; the same number added in a NamedTuple
    with the base's fields passes, and so does every installed plugin."""
    from typing import NamedTuple

    from sphlab.config import load_config
    from sphlab.kernels.m4 import M4Kernel
    from sphlab.registry import numbers_mismatch, registries
    from sphlab.run import assemble
    from sphlab.viscosity.morris import MorrisViscosity

    class Concatenated(MorrisViscosity):
        def compiled_params(self, plugins):
            return super().compiled_params(plugins) + (0.5,)

    class Grandchild(Concatenated):
        pass

    class ConcatMixin:
        def compiled_params(self, plugins):
            return tuple(super().compiled_params(plugins)) + (0.5,)

    class Mixed(ConcatMixin, MorrisViscosity):
        pass

    class Numbers(NamedTuple):
        nu: float
        eta2: float
        h2: float
        c: float

    class Extended(MorrisViscosity):
        def compiled_params(self, plugins):
            return Numbers(*super().compiled_params(plugins), 0.5)

    plugins = {"kernel": M4Kernel()}
    for cls in (Concatenated, Grandchild, Mixed):
        why = numbers_mismatch(cls(), plugins)
        assert why and "\n" not in why and "a plain tuple of 4" in why, (cls, why)
        assert "'pair' comes from MorrisViscosity" in why
        assert "ViscousNumbers's fields nu, eta2, h2" in why
    assert numbers_mismatch(Extended(), plugins) is None

    cfg = load_config(Path(__file__).resolve().parents[1] / "configs" / "rayleigh.yaml")
    shipped = assemble(cfg)
    for family, reg in registries().items():
        for name in reg.entries:
            try:
                plugin = reg.get(name)()
            except Exception:  # a plugin whose parameters have no defaults: not ours to build
                continue
            assert numbers_mismatch(plugin, shipped) is None, (family, name)

    monkeypatch.setattr(registries()["viscosity"], "create", lambda section: Concatenated())
    with pytest.raises(PluginError, match="compiled_params returns a plain tuple"):
        assemble(cfg)
