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
from sphlab.loop_inputs import Kern, Props, Rows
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
    assert kern.sdet is st.sdet and kern.iso is True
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
