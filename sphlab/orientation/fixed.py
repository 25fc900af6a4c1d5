"""A fixed orientation: every kernel's major axis at one given angle (e.g. along x)."""

import math

from pydantic import Field

from ..registry import Params
from . import Orientation


class FixedParams(Params):
    # Angle of the major axis from the x axis, in degrees (0: along the channels' flow).
    angle_deg: float = Field(0.0, ge=-360, le=360, description="major-axis angle from x, degrees")


class FixedOrientation(Orientation):
    name = "fixed"
    description = "every major axis at a given angle (well defined at rest)"
    Params = FixedParams

    def update(self, state) -> None:
        state.p.theta[: state.nf] = math.radians(self.params.angle_deg)
