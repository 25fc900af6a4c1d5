"""The M4 cubic B-spline (Monaghan & Lattanzio 1985), the paper's Eq. 2.

    W(r, h) = sigma / h^2 * { 1 - 3/2 q^2 + 3/4 q^3     0 <= q < 1
                              1/4 (2 - q)^3             1 <= q < 2
                              0                         q >= 2 },   q = r / h,  sigma = 10 / (7 pi).
"""

from __future__ import annotations

import math

import numba as nb

from .base import Kernel


# Branch-free forms (the q < 1 polynomial is the difference of two truncated cubes): the
# pair loops vectorise and run ~2x faster than with an if-chain.
@nb.njit(cache=True, inline="always")
def m4_shape(q):
    a = max(2.0 - q, 0.0)
    b = max(1.0 - q, 0.0)
    return 0.25 * a * a * a - b * b * b


@nb.njit(cache=True, inline="always")
def m4_dshape(q):
    a = max(2.0 - q, 0.0)
    b = max(1.0 - q, 0.0)
    return -0.75 * a * a + 3.0 * b * b


class M4Kernel(Kernel):
    name = "m4"
    description = "circular M4 cubic B-spline, support 2h (paper Eq. 2)"
    support = 2.0
    sigma = 10.0 / (7.0 * math.pi)
    shape = staticmethod(m4_shape)
    dshape = staticmethod(m4_dshape)
