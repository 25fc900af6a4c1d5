"""Morris et al. (1997) laminar viscosity, the paper's Eq. 8 with C_ab = 1.

    dv_a/dt = sum_b m_b 2 nu rho_bar / (rho_a rho_b) * (r_ab . grad_a W_ab) / (|r_ab|^2 + eta^2) * v_ab,
    rho_bar = (rho_a + rho_b) / 2, i.e. mu = rho nu summed as mu_a + mu_b.
"""

import numba as nb

from . import Viscosity


@nb.njit(cache=True, inline="always")
def morris_factor(rx, ry, gx, gy, rho_a, rho_b, m_b, nu, eta2):
    """The scalar that multiplies v_a - v_b in Eq. 8."""
    return m_b * nu * (rho_a + rho_b) / (rho_a * rho_b) * (rx * gx + ry * gy) / (rx * rx + ry * ry + eta2)


@nb.njit(cache=True, inline="always")
def morris_pair(rx, ry, dvx, dvy, gx, gy, rho_a, rho_b, m_b, qa2, qb2, prm):
    """prm: ViscousNumbers (nu, eta2, h2; Viscosity.compiled_params)."""
    k = morris_factor(rx, ry, gx, gy, rho_a, rho_b, m_b, prm.nu, prm.eta2)
    return k * dvx, k * dvy


class MorrisViscosity(Viscosity):
    name = "morris"
    description = "Morris laminar viscosity (paper Eq. 8, C_ab = 1)"
    pair = staticmethod(morris_pair)
