"""The conventional wall model: wall particles add their full corrector vector (paper Sec. 2.3)."""

import numba as nb

from . import WallModel


@nb.njit(cache=True, inline="always")
def project_full(cx, cy, nx, ny, prm):
    return cx, cy


class FullWall(WallModel):
    name = "full"
    description = "conventional walls: the full fluid-wall corrector term (paper Fig. 3)"
    project = staticmethod(project_full)
