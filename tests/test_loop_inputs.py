"""The compiled loops' inputs by name: State's kernel geometry, neighbour rows and particle
constants are named tuples of the very arrays the run holds, and a plugin's compiled numbers
keep their named type (its functions read ``prm.keep``) while a plain tuple still works."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numba as nb
import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.loop_inputs import Kern, OneKern, Props, Rows, single_kernel
from sphlab.registry import compiled_floats
from sphlab.run import assemble
from sphlab.state import State
from sphlab.testing import check_wall_model
from sphlab.viscosity import ViscousNumbers
from sphlab.walls import WallModel, WallParams

ROOT = Path(__file__).resolve().parents[1]


class Two(NamedTuple):
    a: float
    b: float


def test_compiled_numbers_become_floats_of_the_same_type():
    named = compiled_floats(Two(1, 2))
    assert type(named) is Two and named == (1.0, 2.0) and all(type(v) is float for v in named)
    plain = compiled_floats([3, 4])
    assert type(plain) is tuple and plain == (3.0, 4.0)


def test_state_serves_the_runs_own_arrays_by_name():
    plugins = assemble(load_config(ROOT / "configs" / "rayleigh.yaml",
                                   ["scene.length=6", "scene.height=8"]))
    st = State.from_plugins(plugins)
    kern, props, rows = st.kern, st.props, st.nl.rows
    assert isinstance(kern, Kern) and isinstance(props, Props) and isinstance(rows, Rows)
    assert props.m is st.p.m and props.noslip is st.p.noslip and props.curv is st.wall_curv
    assert kern.sdet is st.sdet and type(kern) is OneKern
    assert rows.counts is st.nl.counts and rows.first is st.nl.first
    assert type(st.visc_prm) is ViscousNumbers and st.visc_prm.nu == 0.15
    h = plugins["kernel"].params.h
    assert st.visc_prm.eta2 == pytest.approx(0.01 * h * h) and st.visc_prm.h2 == h * h


@nb.njit(cache=True, inline="always")
def _project_plain(cx, cy, nx, ny, prm):
    c = cx * nx + cy * ny
    return c * nx + prm[0] * (cx - c * nx), c * ny + prm[0] * (cy - c * ny)


class _PlainWall(WallModel):
    """A wall model of the older style: its numbers a plain tuple read by index."""
    name = "plain_partial"
    Params = WallParams
    project = staticmethod(_project_plain)

    def compiled_params(self, plugins):
        return (0.25,)


def test_a_plugin_with_a_plain_tuple_of_numbers_still_passes_its_checks():
    check_wall_model(_PlainWall())
    assert np.allclose(_project_plain(1.0, 2.0, 0.0, 1.0, compiled_floats((0.25,))), (0.25, 2.0))


@nb.njit
def _single(kern):
    return single_kernel(kern)


def test_one_kernel_is_a_type_and_its_loops_agree_with_the_general_ones():
    """Whether a pair's kernel is evaluated once is the geometry's type (a constant in the
    loops); for a circular kernel the loops compiled for a OneKern (one evaluation) and for a
    Kern (the mean of the two particles' equal kernels) agree to round-off, on a jittered
    periodic patch."""
    plugins = assemble(load_config(ROOT / "configs" / "taylor_green.yaml",
                                   ["scene.length=12", "scene.start=lattice"]))
    st = State.from_plugins(plugins)
    one = st.kern
    general = Kern(*one)
    assert type(Kern.of(False, *one)) is Kern and type(Kern.of(True, *one)) is OneKern
    assert _single(one) and not _single(general)
    p, n, w0 = st.p, len(st.p), plugins["kernel"].shape(0.0)
    rng = np.random.default_rng(1)
    x, y = p.x + rng.uniform(-0.1, 0.1, n), p.y + rng.uniform(-0.1, 0.1, n)
    st.nl.update(x, y, st.origin, st.period, force=True)
    rho = {}
    for name, kern in (("one", one), ("general", general)):
        rho[name] = np.empty(n)
        st.passes.density_pass(w0, kern, st.nl.rows, x, y, st.period, p.m, n, rho[name])
    assert np.abs(rho["one"] - rho["general"]).max() <= 1e-14 * rho["general"].max()
    assert rho["general"].std() > 1e-3 * rho["general"].mean()  # the jitter shows in rho
