"""A partial-slip wall: the wall-normal part of a fluid-wall corrector term and a fraction
``keep`` of its tangential part (keep = 0 is sphlab's ``normal_only``, keep = 1 its ``full``).

``keep`` reaches the compiled ``project`` at run time as ``prm.keep``
(:meth:`PartialSlipWall.compiled_params`), so every value runs the same compiled loops.
"""

from typing import NamedTuple

import numba as nb
from pydantic import Field

from sphlab.walls import WallModel, WallParams


class PartialSlipParams(WallParams):
    # Fraction of the tangential corrector term kept: 0 lets the fluid slide (the paper's
    # walls), 1 is the conventional wall that drags a slip flow.
    keep: float = Field(0.5, ge=0, le=1, description="fraction of the tangential corrector term kept")


class PartialSlipNumbers(NamedTuple):
    """What the compiled ``project`` reads."""
    keep: float


@nb.njit(cache=True, inline="always")
def project_partial(cx, cy, nx, ny, prm):
    """c.n n + keep (c - c.n n), with (nx, ny) the wall particle's unit normal."""
    keep = prm.keep
    c = cx * nx + cy * ny
    return c * nx + keep * (cx - c * nx), c * ny + keep * (cy - c * ny)


class PartialSlipWall(WallModel):
    name = "partial_slip"
    description = "the normal part of the wall's corrector term and a fraction keep of the tangential"
    Params = PartialSlipParams
    project = staticmethod(project_partial)

    def compiled_params(self, plugins):
        return PartialSlipNumbers(self.params.keep)
