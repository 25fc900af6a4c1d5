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


def _elliptic_patch(theta_spread):
    """A jittered periodic Taylor-Green patch with the elliptic kernel (f = 0.6), its axes at
    one angle plus a random spread, the tensors filled from them; (state, x, y, pt)."""
    plugins = assemble(load_config(ROOT / "configs" / "taylor_green.yaml", [
        "scene.length=12", "scene.start=lattice", "kernel.name=elliptic", "kernel.f=0.6",
        "viscosity.name=transformed"]))
    st = State.from_plugins(plugins)
    n, rng = len(st.p), np.random.default_rng(1)
    st.p.theta[:] = 0.4 + theta_spread * rng.uniform(-1.0, 1.0, n)
    st.update_tensor(force=True)
    x, y = st.p.x + rng.uniform(-0.1, 0.1, n), st.p.y + rng.uniform(-0.1, 0.1, n)
    st.nl.update(x, y, st.origin, st.period, force=True)
    return st, x, y, rng.uniform(0.5, 1.5, n)


def _passes(st, kern, x, y, pt):
    """rho from the density pass and from the stored-gradient pass, and the correction from
    the pressure pass and from the stored gradients."""
    n, w0, P = len(st.p), st.kernel.shape(0.0), st.passes
    rho, rho_g, out, out_g = np.empty(n), np.empty(n), np.zeros((2, n)), np.zeros((2, n))
    cap = st.nl.rows.table.shape[1]
    pgx, pgy = np.empty((n, cap)), np.empty((n, cap))
    P.density_pass(w0, kern, st.nl.rows, x, y, st.period, st.p.m, n, rho)
    P.density_gradient_pass(w0, kern, st.nl.rows, x, y, st.period, st.p.m, n, rho_g, pgx, pgy)
    P.pressure_pass(kern, st.nl.rows, x, y, st.period, st.props, pt, n, 1.0, False, st.wall_prm,
                    out[0], out[1])
    P.stored_pressure_pass(st.nl.rows, x, y, st.period, st.props, pt, n, 1.0, False,
                           st.wall_prm, pgx, pgy, out_g[0], out_g[1])
    return rho, rho_g, out, out_g


def test_one_kernel_is_a_type_and_agrees_with_two_where_the_kernels_are_equal():
    """Whether a pair's kernel is evaluated once is the geometry's type (a constant in the
    loops). With every particle's axes at one angle the two kinds agree to round-off, in the
    plain and the stored-gradient passes alike; with the axes spread they do not (one kernel
    is then the wrong pair kernel), while each kind's stored-gradient passes still equal its
    plain ones."""
    st, x, y, pt = _elliptic_patch(0.0)
    one = st.kern
    assert type(one) is OneKern and _single(one) and not _single(Kern(*one))
    assert type(Kern.of(False, *one)) is Kern and type(Kern.of(True, *one)) is OneKern
    for a, b in zip(_passes(st, one, x, y, pt), _passes(st, Kern(*one), x, y, pt)):
        assert np.abs(a - b).max() <= 1e-13 * np.abs(b).max()
    st, x, y, pt = _elliptic_patch(0.5)
    assert type(st.kern) is Kern
    two, forced = _passes(st, st.kern, x, y, pt), _passes(st, OneKern(*st.kern), x, y, pt)
    for got in (two, forced):
        rho, rho_g, out, out_g = got
        assert np.abs(rho_g - rho).max() <= 1e-13 * rho.max()
        assert np.abs(out_g - out).max() <= 1e-12 * np.abs(out).max()
    assert np.abs(forced[0] - two[0]).max() > 1e-3 * two[0].max()
