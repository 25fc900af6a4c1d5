"""The paper's viscosity for elliptic kernels: Eq. 8 with the transform coefficient of Eq. 9.

    dv_a/dt = sum_b C_ab m_b 2 nu rho_bar/(rho_a rho_b) (r_ab . grad_a W_ab)/(r_ab^2 + eta^2) v_ab,

    C_ab = ((beta r_x)^2 + (alpha r_y)^2) / (h^2 (r_x^2 + r_y^2))      (Eq. 9, kernel frame,
                                                                       r_x along the major axis).

With the kernel tensor G = diag(1/alpha, 1/beta) R(-theta) and alpha beta = h^2,
h^2 |G r|^2 = (beta/alpha) r_x^2 + (alpha/beta) r_y^2 = (beta^2 r_x^2 + alpha^2 r_y^2) / h^2, so

    C = h^2 |G r|^2 / |r|^2:  alpha/beta for a pair along the minor axis, beta/alpha along the
    major axis, 1 for the circular kernel (docs/method.md, "Viscosity").

C is evaluated in both particles' frames and averaged,

    C_ab = h^2 (|G_a r|^2 + |G_b r|^2) / (2 |r|^2),

so that C_ab = C_ba and the pair force stays antisymmetric (linear momentum is conserved). C is
a ratio of two quadratic forms in r, bounded by alpha/beta, so it needs no eta: coincident
particles take C = 1, where the Morris factor vanishes anyway. For f = 0 this is ``morris``.
In the continuum limit the operator is the isotropic nu (u_xx + u_yy) for every f: without
C_ab the elliptic kernel would diffuse 2 alpha / (alpha + beta) times nu along its major axis and
2 beta / (alpha + beta) times nu across it (tests/test_transformed_viscosity.py).
"""

import numba as nb

from . import Viscosity
from .morris import morris_factor


@nb.njit(cache=True, inline="always")
def transform_coefficient(rx, ry, qa2, qb2, h2):
    """Eq. 9 symmetrised: the mean of h^2 |G r|^2 / |r|^2 in a's and b's kernel frames."""
    r2 = rx * rx + ry * ry
    if r2 <= 0.0:
        return 1.0
    return 0.5 * h2 * (qa2 + qb2) / r2


@nb.njit(cache=True, inline="always")
def transformed_pair(rx, ry, dvx, dvy, gx, gy, rho_a, rho_b, m_b, qa2, qb2, prm):
    """prm: ViscousNumbers (nu, eta2, h2; Viscosity.compiled_params)."""
    k = transform_coefficient(rx, ry, qa2, qb2, prm.h2) * morris_factor(
        rx, ry, gx, gy, rho_a, rho_b, m_b, prm.nu, prm.eta2)
    return k * dvx, k * dvy


class TransformedViscosity(Viscosity):
    name = "transformed"
    description = "Morris viscosity with the elliptic transform coefficient C_ab (paper Eq. 8-9)"
    pair = staticmethod(transformed_pair)
