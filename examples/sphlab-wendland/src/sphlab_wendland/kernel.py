"""The Wendland C2 kernel in two dimensions (Wendland 1995, Adv. Comput. Math. 4, 389;
Dehnen & Aly 2012, MNRAS 425, 1068, Table 1):

    W(r, h) = sigma / h^2 * (1 - q/2)^4 (2 q + 1)   for 0 <= q < 2,   0 beyond;   q = r / h,

    sigma = 7 / (4 pi), since 2 pi * int_0^2 (1 - q/2)^4 (2 q + 1) q dq = 2 pi * 2/7 = 4 pi / 7,

    dw/dq = -5 q (1 - q/2)^3.

Unlike the M4 spline its Fourier transform is positive, so it does not suffer the pairing
instability at large neighbour numbers (Dehnen & Aly 2012), which makes it a common choice for
larger h / dx. sphlab evaluates every kernel through a per-particle tensor G, W = sigma det(G)
w(|G r|) (sphlab.kernels.tensor); a kernel plugin gives only the shape w(q), its support and
sigma. shape and dshape must be module-level numba functions: the engine binds them into its
compiled loops by import (sphlab.specialize) so that numba inlines them and caches the result.
"""

from __future__ import annotations

import math

import numba as nb

from sphlab.kernels import Kernel


@nb.njit(cache=True, inline="always")
def wendland_c2_shape(q):
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return t * t * t * t * (2.0 * q + 1.0)
    return 0.0


@nb.njit(cache=True, inline="always")
def wendland_c2_dshape(q):
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return -5.0 * q * t * t * t
    return 0.0


class WendlandC2Kernel(Kernel):
    """Circular Wendland C2 kernel, support 2h; its Params are the kernel base's (h only)."""

    name = "wendland_c2"
    description = "circular Wendland C2 kernel, support 2h (Wendland 1995; example plugin)"
    support = 2.0
    sigma = 7.0 / (4.0 * math.pi)
    shape = staticmethod(wendland_c2_shape)
    dshape = staticmethod(wendland_c2_dshape)
