"""Pair symmetrisations: one kernel for a pair of particles with different tensors G_a, G_b.

With per-particle orientations W(r; G_a) != W(r; G_b), and a pair term built from either one
alone is not antisymmetric, so linear momentum is not conserved. Both choices here give a
W_ab(r) that is even in r, hence an antisymmetric grad_a W_ab:

* ``mean_kernel``: W_ab = (W(r; G_a) + W(r; G_b)) / 2, the mean of the two kernels and of
  their gradients (each term normal to its own contours);
* ``mean_metric``: W_ab = W(r; M_ab) with the mean metric M_ab = (G_a^T G_a + G_b^T G_b) / 2,
  q^2 = r^T M_ab r, normalised by sqrt(det M_ab) (after Owen et al.'s ASPH, which averages the
  tensors; the metric is used because G and -G, an axis at theta and theta + pi, are the same
  ellipse). One kernel evaluation per pair, contours of one ellipse.

The functions take the shape as an argument and are inlined into the engine's cached loops
(:mod:`sphlab.schemes.passes` binds the pair a kernel asks for); they are never cached alone.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .tensor import _radial, grad_w_g, w_g


@nb.njit(inline="always")
def mean_kernel_w(shape, iso, rx, ry, sa, sb, ga0, ga1, ga2, ga3, gb0, gb1, gb2, gb3):
    wa = w_g(shape, sa, rx, ry, ga0, ga1, ga2, ga3)
    if iso:
        return wa
    return 0.5 * (wa + w_g(shape, sb, rx, ry, gb0, gb1, gb2, gb3))


@nb.njit(inline="always")
def mean_kernel_grad(dshape, iso, rx, ry, sa, sb, ga0, ga1, ga2, ga3, gb0, gb1, gb2, gb3):
    gx, gy = grad_w_g(dshape, sa, rx, ry, ga0, ga1, ga2, ga3)
    if iso:
        return gx, gy
    hx, hy = grad_w_g(dshape, sb, rx, ry, gb0, gb1, gb2, gb3)
    return 0.5 * (gx + hx), 0.5 * (gy + hy)


@nb.njit(inline="always")
def _mean_metric(sa, ga0, ga1, ga2, ga3, gb0, gb1, gb2, gb3):
    """(M00, M01, M11, sigma sqrt(det M)) of the mean metric; sigma = sa / |det G_a|."""
    m00 = 0.5 * (ga0 * ga0 + ga2 * ga2 + gb0 * gb0 + gb2 * gb2)
    m01 = 0.5 * (ga0 * ga1 + ga2 * ga3 + gb0 * gb1 + gb2 * gb3)
    m11 = 0.5 * (ga1 * ga1 + ga3 * ga3 + gb1 * gb1 + gb3 * gb3)
    sigma = sa / abs(ga0 * ga3 - ga1 * ga2)
    return m00, m01, m11, sigma * np.sqrt(m00 * m11 - m01 * m01)


@nb.njit(inline="always")
def mean_metric_w(shape, iso, rx, ry, sa, sb, ga0, ga1, ga2, ga3, gb0, gb1, gb2, gb3):
    if iso:
        return w_g(shape, sa, rx, ry, ga0, ga1, ga2, ga3)
    m00, m01, m11, s = _mean_metric(sa, ga0, ga1, ga2, ga3, gb0, gb1, gb2, gb3)
    return s * shape(np.sqrt(m00 * rx * rx + 2.0 * m01 * rx * ry + m11 * ry * ry))


@nb.njit(inline="always")
def mean_metric_grad(dshape, iso, rx, ry, sa, sb, ga0, ga1, ga2, ga3, gb0, gb1, gb2, gb3):
    """grad_r W = sigma sqrt(det M) w'(q) M r / q."""
    if iso:
        return grad_w_g(dshape, sa, rx, ry, ga0, ga1, ga2, ga3)
    m00, m01, m11, s = _mean_metric(sa, ga0, ga1, ga2, ga3, gb0, gb1, gb2, gb3)
    mx = m00 * rx + m01 * ry
    my = m01 * rx + m11 * ry
    d = _radial(dshape, s, np.sqrt(rx * mx + ry * my))
    return d * mx, d * my


# name -> (pair W, pair grad W): what a kernel's ``pair`` parameter selects.
PAIRS = {
    "mean_kernel": (mean_kernel_w, mean_kernel_grad),
    "mean_metric": (mean_metric_w, mean_metric_grad),
}
