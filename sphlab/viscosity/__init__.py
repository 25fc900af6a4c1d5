"""Viscosity operators: the explicit viscous acceleration of the predictor.

An operator contributes ``pair(rx, ry, dvx, dvy, gx, gy, rho_a, rho_b, m_b, qa2, qb2, prm)
-> (ax, ay)``: the acceleration of particle a due to b, with r = r_a - r_b, dv = v_a - v_b,
(gx, gy) the symmetrised grad_a W_ab, qa2 = |G_a r|^2 and qb2 = |G_b r|^2 the squared kernel
coordinates of the pair in a's and b's frames, and ``prm`` the operator's
:meth:`compiled_params`: by default ``ViscousNumbers(nu, eta2, h2)`` (eta^2 and h^2 as squared
lengths), read by name; an operator with more numbers returns a named tuple of its own with
``nu`` first (the engine's moment pass divides by ``prm[0]``). The kinematic viscosity ``nu``
is the operator's parameter; scenes read it for their analytic references.
"""

from typing import ClassVar, NamedTuple

from pydantic import Field

from ..registry import Params, Plugin


class ViscosityParams(Params):
    # Kinematic viscosity in normalised units (h = 1, U = 1). The paper's Rayleigh flow: 0.15.
    nu: float = Field(0.0, ge=0, description="kinematic viscosity")
    # eta^2 in |r|^2 + eta^2 keeps the operator finite for coincident particles (in h^2).
    eta2: float = Field(0.01, gt=0, description="regulariser of 1/|r|^2, in h^2")


class ViscousNumbers(NamedTuple):
    """A viscosity operator's numbers as its compiled ``pair`` reads them."""
    nu: float  # kinematic viscosity
    eta2: float  # the regulariser eta^2 of 1 / (|r|^2 + eta^2), a squared length
    h2: float  # the kernel's h^2


class Viscosity(Plugin):
    family = "viscosity"
    Params = ViscosityParams
    pair: ClassVar = None  # staticmethod(numba dispatcher)

    @property
    def nu(self) -> float:
        return self.params.nu

    @property
    def active(self) -> bool:
        return self.params.nu > 0.0

    def compiled_params(self, plugins: dict) -> tuple[float, ...]:
        """(nu, eta^2 as a squared length, h^2): eta2 is given in units of h^2."""
        h = plugins["kernel"].params.h
        return ViscousNumbers(self.params.nu, self.params.eta2 * h * h, h * h)
