"""No viscosity: the inviscid cases (uniform and parabolic channel, annulus)."""

from pydantic import Field

from ..registry import Params
from . import Viscosity


class NoViscosityParams(Params):
    nu: float = Field(0.0, ge=0, le=0, description="always 0: the fluid is inviscid")


class NoViscosity(Viscosity):
    name = "none"
    description = "inviscid: no viscous term"
    Params = NoViscosityParams
    pair = None
