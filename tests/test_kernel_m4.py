"""The M4 kernel (paper Eq. 2) and its tensor form W = sigma det(G) w(|G r|).

References are independent of the code under test: the piecewise polynomial written out here,
scipy quadrature, central finite differences, and the ellipse geometry of Eq. 6-7.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from quadrature import grid_integral
from sphlab.kernels.m4 import M4Kernel, m4_dshape, m4_shape
from sphlab.kernels.tensor import grad_w_g, tensor_arrays, w_g

SIGMA = 10.0 / (7.0 * math.pi)


def reference_w(q):
    """Eq. 2 as printed in docs/method.md, without the normalisation."""
    if q < 1.0:
        return 1.0 - 1.5 * q ** 2 + 0.75 * q ** 3
    if q < 2.0:
        return 0.25 * (2.0 - q) ** 3
    return 0.0


def test_plugin_constants():
    k = M4Kernel()
    assert k.name == "m4"
    assert k.support == 2.0
    assert k.sigma == pytest.approx(SIGMA, rel=1e-15)
    assert k.axes() == (1.0, 1.0)
    assert not k.anisotropic
    assert k.radius == 2.0
    k2 = M4Kernel(M4Kernel.Params(h=1.3))
    assert k2.radius == pytest.approx(2.6)
    assert M4Kernel.shape is m4_shape and M4Kernel.dshape is m4_dshape


@pytest.mark.parametrize("q", np.linspace(0.0, 2.6, 53).tolist() + [0.999999, 1.0, 1.999999])
def test_shape_matches_eq2(q):
    assert m4_shape(q) == pytest.approx(reference_w(q), abs=1e-14)


@pytest.mark.parametrize("h", [0.5, 1.0, 1.3, 2.7])
def test_radial_integral_is_one(h):
    """2 pi int_0^2h sigma/h^2 w(r/h) r dr = 1 (scipy quadrature, breakpoints at h and 2h)."""
    val, err = integrate.quad(lambda r: 2 * math.pi * r * SIGMA / h ** 2 * m4_shape(r / h),
                              0.0, 3.0 * h, points=[h, 2.0 * h], epsabs=1e-13, limit=200)
    assert val == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("h", [0.7, 1.0, 1.6])
def test_circular_tensor_kernel_integrates_to_one(h):
    """The same through w_g with G = I/h and sigma det(G) = sigma/h^2, on a 2-D grid."""
    total = grid_integral(m4_shape, SIGMA / h ** 2, 1.0 / h, 0.0, 0.0, 1.0 / h, 2.2 * h,
                          4.4 * h / 400)
    assert total == pytest.approx(1.0, abs=2e-5)


@pytest.mark.parametrize("theta,f", [(0.0, 0.5), (0.7, 0.6), (-2.1, 0.3), (1.5707963, 0.7)])
@pytest.mark.parametrize("h", [1.0, 1.4])
def test_elliptic_kernel_integrates_to_one(theta, f, h):
    """Eq. 6-7: alpha = h / sqrt(1 - f), beta = h sqrt(1 - f), alpha beta = h^2, integral 1."""
    a, b = h / math.sqrt(1 - f), h * math.sqrt(1 - f)
    assert a * b == pytest.approx(h * h)
    g = [float(c[0]) for c in tensor_arrays(np.array([theta]), a, b)]
    det = g[0] * g[3] - g[1] * g[2]
    assert det == pytest.approx(1.0 / (a * b))
    total = grid_integral(m4_shape, SIGMA * det, *g, 2.05 * a, 4.1 * a / 700)
    assert total == pytest.approx(1.0, abs=1e-4)


def test_compact_support_and_continuity():
    for q in [2.0, 2.0 + 1e-12, 2.5, 10.0, 1e6]:
        assert m4_shape(q) == 0.0
        assert m4_dshape(q) == 0.0
    # Continuous in value and slope at the joints q = 1 and q = 2.
    for q0 in [1.0, 2.0]:
        eps = 1e-9
        assert m4_shape(q0 - eps) == pytest.approx(m4_shape(q0 + eps), abs=1e-8)
        assert m4_dshape(q0 - eps) == pytest.approx(m4_dshape(q0 + eps), abs=1e-8)
    assert m4_shape(1.0) == pytest.approx(0.25)
    assert m4_shape(0.0) == 1.0
    assert m4_dshape(0.0) == 0.0
    # Positive and decreasing on its support.
    qs = np.linspace(0, 1.999, 500)
    w = np.array([m4_shape(q) for q in qs])
    assert np.all(w > 0) and np.all(np.diff(w) < 0)


@pytest.mark.parametrize("q", np.linspace(0.01, 2.3, 47).tolist())
def test_dshape_is_the_derivative(q):
    eps = 1e-6
    fd = (m4_shape(q + eps) - m4_shape(q - eps)) / (2 * eps)
    assert m4_dshape(q) == pytest.approx(fd, abs=1e-7)


# ---------------------------------------------------------------------------------------------
# The tensor form


def kernel_tensor(theta, a, b):
    return [float(c[0]) for c in tensor_arrays(np.array([theta]), a, b)]


@pytest.mark.parametrize("theta,a,b", [(0.3, 1.4, 0.7), (-1.2, 2.0, 0.5), (2.5, 1.1, 0.9)])
def test_tensor_orientation(theta, a, b):
    """The major axis (scale a) points along theta: the support ends at 2a there, 2b across."""
    g = kernel_tensor(theta, a, b)
    sd = SIGMA / (a * b)
    e = np.array([math.cos(theta), math.sin(theta)])
    n = np.array([-math.sin(theta), math.cos(theta)])
    for axis, scale in [(e, a), (n, b)]:
        for sign in (1, -1):
            assert w_g(m4_shape, sd, *(sign * 0.999 * 2 * scale * axis), *g) > 0.0
            assert w_g(m4_shape, sd, *(sign * 1.001 * 2 * scale * axis), *g) == 0.0
    # q = sqrt((x'/a)^2 + (y'/b)^2) at a generic point, written out in the kernel frame.
    r = np.array([0.37, -0.81])
    xp, yp = r @ e, r @ n
    q = math.hypot(xp / a, yp / b)
    assert w_g(m4_shape, sd, *r, *g) == pytest.approx(sd * reference_w(q), rel=1e-13)


def finite_difference_grad(g, sd, rx, ry, eps=1e-6):
    gx = (w_g(m4_shape, sd, rx + eps, ry, *g) - w_g(m4_shape, sd, rx - eps, ry, *g)) / (2 * eps)
    gy = (w_g(m4_shape, sd, rx, ry + eps, *g) - w_g(m4_shape, sd, rx, ry - eps, *g)) / (2 * eps)
    return np.array([gx, gy])


POINTS = [(0.3, 0.2), (-0.9, 0.4), (1.2, -1.1), (0.05, -1.6), (1.7, 0.3), (-0.4, -0.45)]


@pytest.mark.parametrize("h", [1.0, 1.3])
@pytest.mark.parametrize("r", POINTS)
def test_circular_gradient_against_finite_differences(h, r):
    g = [1.0 / h, 0.0, 0.0, 1.0 / h]
    sd = SIGMA / h ** 2
    grad = np.array(grad_w_g(m4_dshape, sd, *r, *g))
    assert np.allclose(grad, finite_difference_grad(g, sd, *r), rtol=1e-6, atol=1e-8)
    # Circular: radial, pointing inward (W falls off outward) wherever |r| < 2h.
    rv = np.array(r)
    if np.linalg.norm(rv) < 2 * h:
        assert abs(rv[0] * grad[1] - rv[1] * grad[0]) < 1e-12
        assert rv @ grad < 0


@pytest.mark.parametrize("theta,a,b", [(0.4, 1.4, 0.7), (2.2, 1.8, 0.6),
                                       (-1.0, 1.0 / math.sqrt(0.4), math.sqrt(0.4))])
@pytest.mark.parametrize("r", POINTS)
def test_elliptic_gradient_against_finite_differences(theta, a, b, r):
    g = kernel_tensor(theta, a, b)
    sd = SIGMA / (a * b)
    grad = np.array(grad_w_g(m4_dshape, sd, *r, *g))
    fd = finite_difference_grad(g, sd, *r)
    assert np.allclose(grad, fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("theta,a,b", [(0.4, 1.4, 0.7), (-2.0, 1.8, 0.6)])
@pytest.mark.parametrize("q,phi", [(0.5, 0.3), (1.2, 1.0), (1.7, 2.4), (0.9, -0.8)])
def test_elliptic_gradient_is_normal_to_the_contours(theta, a, b, q, phi):
    """On the contour q = const, parametrised in the kernel frame as (a q cos phi, b q sin phi),
    the gradient is perpendicular to the tangent (-a sin phi, b cos phi), and not radial."""
    c, s = math.cos(theta), math.sin(theta)
    rot = np.array([[c, -s], [s, c]])  # kernel frame -> world
    r = rot @ np.array([a * q * math.cos(phi), b * q * math.sin(phi)])
    tangent = rot @ np.array([-a * math.sin(phi), b * math.cos(phi)])
    g = kernel_tensor(theta, a, b)
    sd = SIGMA / (a * b)
    grad = np.array(grad_w_g(m4_dshape, sd, *r, *g))
    gn = np.linalg.norm(grad)
    assert gn > 1e-3
    assert abs(grad @ tangent) / (gn * np.linalg.norm(tangent)) < 1e-12  # normal to the contour
    sin_to_radial = abs(r[0] * grad[1] - r[1] * grad[0]) / (gn * np.linalg.norm(r))
    assert sin_to_radial > 0.05  # off the principal axes, clearly not along r
    assert r @ grad < 0  # W decreases outward


def test_gradient_at_the_origin_is_zero():
    g = kernel_tensor(0.3, 1.4, 0.7)
    assert grad_w_g(m4_dshape, SIGMA, 0.0, 0.0, *g) == (0.0, 0.0)
    assert w_g(m4_shape, SIGMA / (1.4 * 0.7), 0.0, 0.0, *g) == pytest.approx(SIGMA / (1.4 * 0.7))
