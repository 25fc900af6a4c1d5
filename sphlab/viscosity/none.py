"""No viscosity: the inviscid cases (uniform and parabolic channel, annulus)."""

import numba as nb
from pydantic import Field

from ..registry import Params
from . import Viscosity


class NoViscosityParams(Params):
    nu: float = Field(0.0, ge=0, le=0, description="always 0: the fluid is inviscid")


@nb.njit(cache=True, inline="always")
def no_pair(rx, ry, dvx, dvy, gx, gy, rho_a, rho_b, m_b, qa2, qb2, prm):
    return 0.0, 0.0


class NoViscosity(Viscosity):
    name = "none"
    description = "inviscid: no viscous term"
    Params = NoViscosityParams
    pair = staticmethod(no_pair)

    def compiled_params(self, plugins: dict) -> tuple[float, ...]:
        return ()
