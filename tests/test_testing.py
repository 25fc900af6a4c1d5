"""sphlab.testing: the exported plugin checks pass every built-in plugin and catch broken ones.

Each broken plugin here has one planted defect (a wrong constant, a wrong sign, a support too
short, a function the engine cannot bind), and the check must name that defect. The good
example plugins are the ones docs/plugins.md walks through.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest
from pydantic import Field

from sphlab.kernels import Kernel
from sphlab.kernels.m4 import M4Kernel, m4_dshape, m4_shape
from sphlab.orientation import Orientation
from sphlab.registry import Params, registry
from sphlab.testing import check_kernel, check_orientation, check_wall_model
from sphlab.walls import WallModel
from sphlab.walls.full import project_full

# ---------------------------------------------------------------------------------------------
# Every installed plugin passes


@pytest.mark.parametrize("name", registry("kernel").names())
def test_installed_kernels_pass(name):
    check_kernel(registry("kernel").get(name))


@pytest.mark.parametrize("f,rule", [(0.3, "sqrt"), (0.6, "sqrt"), (0.6, "linear"), (0.9, "linear")])
def test_elliptic_kernels_pass_at_every_orientation(f, rule):
    cls = registry("kernel").get("elliptic")
    check_kernel(cls(cls.Params(f=f, axes_rule=rule)))


@pytest.mark.parametrize("name", registry("wall_model").names())
def test_installed_wall_models_pass(name):
    check_wall_model(registry("wall_model").get(name))


@pytest.mark.parametrize("name", registry("orientation").names())
def test_installed_orientations_pass(name):
    check_orientation(registry("orientation").get(name))


# ---------------------------------------------------------------------------------------------
# Kernels with one defect each


class WrongSigma(M4Kernel):
    name = "wrong_sigma"
    sigma = 1.0 / math.pi  # the M4's 1-D-style constant, not 10 / (7 pi)


class ShortSupport(M4Kernel):
    name = "short_support"
    support = 1.5  # the M4 shape is nonzero up to q = 2


@nb.njit(cache=True)
def m4_dshape_wrong_sign(q):
    return -m4_dshape(q) if q < 1.0 else m4_dshape(q)


class WrongGradient(M4Kernel):
    name = "wrong_gradient"
    dshape = staticmethod(m4_dshape_wrong_sign)


def _python_shape(q):
    return m4_shape(q)


class NotCompiled(M4Kernel):
    name = "not_compiled"
    shape = staticmethod(_python_shape)


def _make_closure():
    @nb.njit
    def shape(q):
        return m4_shape(q)

    return shape


class NotModuleLevel(M4Kernel):
    name = "not_module_level"
    shape = staticmethod(_make_closure())


@nb.njit(cache=True)
def gaussian_shape(q):  # never reaches zero: no compact support
    return math.exp(-q * q)


@nb.njit(cache=True)
def gaussian_dshape(q):
    return -2.0 * q * math.exp(-q * q)


class Gaussian(Kernel):
    name = "gaussian"
    support = 3.0
    sigma = 1.0 / math.pi
    shape = staticmethod(gaussian_shape)
    dshape = staticmethod(gaussian_dshape)


BROKEN_KERNELS = [
    (WrongSigma, "normalisation: the integral of sigma det(G) w(|G r|) over the plane is 0.7"),
    (ShortSupport, "compact support: at q = 1.5 >= support 1.5, w = 0.03125"),
    (WrongGradient, "dshape(q) disagrees with finite differences of shape"),
    (NotCompiled, "shape: the plugin function bound as 'shape'"),
    (NotModuleLevel, "must be a module-level @numba.njit function"),
    (Gaussian, "compact support: at q = 3 >= support 3"),
]


@pytest.mark.parametrize("cls,message", BROKEN_KERNELS, ids=[b[0].name for b in BROKEN_KERNELS])
def test_broken_kernels_are_caught(cls, message):
    with pytest.raises(AssertionError) as exc:
        check_kernel(cls)
    text = str(exc.value)
    assert text.startswith(f"kernel {cls.name!r} ({__name__}.{cls.__qualname__})"), text
    assert message in text, text


@nb.njit(cache=True)
def truncated_shape(q):
    return math.exp(-q * q) if q < 3.0 else 0.0


@nb.njit(cache=True)
def truncated_dshape(q):
    return -2.0 * q * math.exp(-q * q) if q < 3.0 else 0.0


class Truncated(Gaussian):
    name = "truncated"
    shape = staticmethod(truncated_shape)
    dshape = staticmethod(truncated_dshape)


def test_a_kernel_that_jumps_to_zero_at_its_support_is_caught():
    """A Gaussian cut off at q = 3: zero beyond, but exp(-9) just inside (a force jump)."""
    with pytest.raises(AssertionError, match=r"w\(q\) jumps to 0 at the support: .* 0\.00012"):
        check_kernel(Truncated)


# ---------------------------------------------------------------------------------------------
# Wall models: the documented one (docs/plugins.md, examples/sphlab-plate) and broken ones


@nb.njit(cache=True)
def project_sticky(cx, cy, nx, ny, prm):  # halves the normal part: fluid leaks into the wall
    return 0.5 * cx, 0.5 * cy


@nb.njit(cache=True)
def project_pushing(cx, cy, nx, ny, prm):  # doubles the tangential part: the wall drives the flow
    c = cx * nx + cy * ny
    return c * nx + 2.0 * (cx - c * nx), c * ny + 2.0 * (cy - c * ny)


@nb.njit(cache=True)
def project_old_signature(cx, cy, nx, ny):  # sphlab <= 0.3: no parameter tuple
    return cx, cy


@nb.njit(cache=True)
def project_biased(cx, cy, nx, ny, prm):  # keeps tangential motion only along walls facing y
    c = cx * nx + cy * ny
    k = ny * ny
    return c * nx + k * (cx - c * nx), c * ny + k * (cy - c * ny)


def _wall(fn, name):
    return type(name, (WallModel,), {"name": name, "project": staticmethod(fn)})


@pytest.mark.parametrize("fn,message", [
    (project_sticky, "the wall-normal part changed"),
    (project_pushing, "the tangential part grew"),
    (project_biased, "not rotation-equivariant"),
    (project_old_signature, r"project must take \(cx, cy, nx, ny, prm\)"),
], ids=["sticky", "pushing", "biased", "old-signature"])
def test_broken_wall_models_are_caught(fn, message):
    with pytest.raises(AssertionError, match=message):
        check_wall_model(_wall(fn, fn.__name__))


def test_a_wall_model_without_the_family_parameters_is_caught():
    from sphlab.registry import Params

    class OwnParams(Params):
        stickiness: float = 0.5

    wall = type("own_params", (WallModel,), {"name": "own_params", "Params": OwnParams,
                                             "project": staticmethod(project_full)})
    with pytest.raises(AssertionError, match="must derive from sphlab.walls.WallParams"):
        check_wall_model(wall)


def test_the_documented_wall_model_passes():
    """examples/sphlab-plate's partial-slip wall, with its parameter at both ends and between
    (its own tests check the values; these are the contract's checks)."""
    walls = pytest.importorskip("sphlab_plate.walls", reason="pip install -e examples/sphlab-plate")
    for keep in (0.0, 0.3, 1.0):
        check_wall_model(walls.PartialSlipWall(walls.PartialSlipParams(keep=keep)))


# ---------------------------------------------------------------------------------------------
# Orientation strategies: a good one (docs/plugins.md) and broken ones


class RadialParams(Params):
    # The centre the axes point away from (the annulus's centre is the origin).
    x0: float = Field(0.0, description="centre x")
    y0: float = Field(0.0, description="centre y")


@nb.njit(cache=True, parallel=True)
def radial_axes(x, y, x0, y0, nf, theta):
    for a in nb.prange(nf):
        theta[a] = math.atan2(y[a] - y0, x[a] - x0)


class RadialOrientation(Orientation):
    """Major axis along the radius from a centre: across the annulus's streamlines (a control)."""

    name = "radial"
    description = "major axis along the radius from (x0, y0)"
    Params = RadialParams

    def update(self, state):
        p = state.p
        radial_axes(p.x, p.y, self.params.x0, self.params.y0, state.nf, p.theta)


class NaNOrientation(Orientation):
    name = "nan_axes"

    def update(self, state):
        state.p.theta[: state.nf] = np.nan


class MeddlingOrientation(Orientation):
    name = "meddling"

    def update(self, state):
        state.p.theta[: state.nf] = 0.0
        state.p.vx[0] += 1.0  # a strategy must only set angles


class WallOrientation(Orientation):
    name = "wall_axes"

    def update(self, state):
        state.p.theta[:] = 0.25  # the walls' too


class RandomOrientation(Orientation):
    name = "random_axes"

    def update(self, state):
        state.p.theta[: state.nf] = np.random.default_rng().uniform(0, np.pi, state.nf)


class HeadingOrientation(Orientation):
    """Takes the velocity's heading, not its axis: turns by pi when the flow reverses."""

    name = "heading"

    def update(self, state):
        p, nf = state.p, state.nf
        p.theta[:nf] = 0.5 * np.arctan2(p.vy[:nf], p.vx[:nf])


@pytest.mark.parametrize("cls,message", [
    (NaNOrientation, "update left .* fluid angles non-finite"),
    (MeddlingOrientation, "update changed vx"),
    (WallOrientation, "update changed the wall particles theta"),
    (RandomOrientation, "update is not deterministic"),
    (HeadingOrientation, r"v -> -v turns particle \d+'s axis"),
], ids=["nan", "meddling", "walls", "random", "heading"])
def test_broken_orientations_are_caught(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_orientation(cls)


def test_the_documented_orientation_passes():
    check_orientation(RadialOrientation)
    check_orientation(HeadingOrientation, sign_symmetric=False)  # a strategy may opt out
