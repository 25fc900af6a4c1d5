"""Shared fixtures.

``fake_registries`` replaces the entry-point registries with a small, fixed set of fake plugins,
so that the config and CLI tests do not depend on which scenes and schemes are installed (the
plugin families are being written in parallel). The real M4 kernel is among them, so the kernel
family still holds the built-in plugin.
"""

from __future__ import annotations

import pytest
from pydantic import Field

from sphlab import registry
from sphlab.kernels.m4 import M4Kernel
from sphlab.registry import Params, Plugin, Registry


class _WallGeometry(Params):
    rows: int = Field(3, ge=1)
    spacing: float = Field(1.0, gt=0)


class _ChannelParams(Params):
    width: float = Field(37.68, gt=0, description="channel height")
    nx: int = Field(20, ge=2)
    walls: _WallGeometry = _WallGeometry()  # a nested model, as scenes may have


class FakeChannel(Plugin):
    family = "scene"
    name = "channel"
    description = "fake scene: a channel"
    Params = _ChannelParams


class _AnnulusParams(Params):
    r_inner: float = Field(26.0, gt=0)
    r_outer: float = Field(40.0, gt=0)


class FakeAnnulus(Plugin):
    family = "scene"
    name = "annulus"
    description = "fake scene: an annulus"
    Params = _AnnulusParams


class _DHParams(Params):
    C: float = Field(1.0, ge=0, le=10)
    iterations: int = Field(1, ge=1, le=64)


class FakeDensityHomogenization(Plugin):
    family = "scheme"
    name = "density_homogenization"
    description = "fake scheme"
    Params = _DHParams


class _ISPHParams(Params):
    tol: float = Field(1e-6, gt=0)


class FakeISPH(Plugin):
    family = "scheme"
    name = "isph"
    description = "fake projection scheme"
    Params = _ISPHParams


class _EllipticParams(Params):
    h: float = Field(1.0, gt=0)
    f: float = Field(0.0, ge=0, lt=1)


class FakeElliptic(Plugin):
    family = "kernel"
    name = "elliptic_m4"
    description = "fake elliptic kernel"
    Params = _EllipticParams


class FakeNormalOnly(Plugin):
    family = "wall_model"
    name = "normal_only"
    description = "fake wall model"


class FakeFullWall(Plugin):
    family = "wall_model"
    name = "full"
    description = "fake wall model"


class FakeNoViscosity(Plugin):
    family = "viscosity"
    name = "none"
    description = "fake inviscid"


class _MorrisParams(Params):
    nu: float = Field(0.15, gt=0)
    eta: float = Field(0.01, ge=0)


class FakeMorris(Plugin):
    family = "viscosity"
    name = "morris"
    description = "fake Morris viscosity"
    Params = _MorrisParams


class _FixedParams(Params):
    theta: float = Field(0.0, ge=-3.2, le=3.2)


class FakeFixed(Plugin):
    # The only orientation plugin: its family is a one-member section (no union), a case the
    # error messages must handle as well as the tagged unions.
    family = "orientation"
    name = "fixed"
    description = "fake fixed orientation"
    Params = _FixedParams


FAKE_PLUGINS = {
    "scene": [FakeChannel, FakeAnnulus],
    "scheme": [FakeDensityHomogenization, FakeISPH],
    "kernel": [M4Kernel, FakeElliptic],
    "wall_model": [FakeNormalOnly, FakeFullWall],
    "viscosity": [FakeNoViscosity, FakeMorris],
    "orientation": [FakeFixed],
}


def make_registries(plugins: dict[str, list[type[Plugin]]]) -> dict[str, Registry]:
    regs = {}
    for family, group in registry.FAMILIES.items():
        reg = Registry(family, group)
        for cls in plugins.get(family, []):
            reg.add(cls, f"tests (fake {family} {cls.name})")
        regs[family] = reg
    return regs


@pytest.fixture
def use_registries(monkeypatch):
    """Install a given plugin set: ``use_registries({family: [classes]})``."""

    def install(plugins):
        monkeypatch.setattr(registry, "_REGISTRIES", make_registries(plugins))
        return registry._REGISTRIES

    yield install  # monkeypatch restores the real registries, and the schema follows them


@pytest.fixture
def fake_registries(use_registries):
    return use_registries(FAKE_PLUGINS)


@pytest.fixture
def one_thread():
    """One numba thread, as sphlab run uses by default (and the same bits)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


# The files whose tests take a minute or more on the 2-core machine (the one cold compile, a
# package's own suite, every study's figures, the bad-input subprocesses) run first:
# `--dist loadfile` hands a worker a whole file, and one of these started last kept one worker
# busy for its minute while the other idled. A scheduling hint only: the order within a file,
# and of every other file, is kept. The dask and signal tests, whose clusters and signals
# run against the clock, stay where they were, away from the first minute's compiling.
LONG_FIRST = ("test_timing.py", "test_plugin_example_plate.py", "test_figures.py",
              "test_bounded_input.py")


def pytest_collection_modifyitems(items):
    rank = {name: i for i, name in enumerate(LONG_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
