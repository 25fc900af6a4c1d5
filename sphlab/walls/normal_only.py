"""The paper's wall model (Sec. 2.3, Fig. 4): keep only the wall-normal part of a fluid-wall
corrector term, so fluid particles slide along the wall instead of locking into triangles with
the wall particles. The tangential part is what makes conventional walls drag a slip flow.
"""

import numba as nb

from . import WallModel


@nb.njit(cache=True, inline="always")
def project_normal(cx, cy, nx, ny, prm):
    c = cx * nx + cy * ny
    return c * nx, c * ny


class NormalOnlyWall(WallModel):
    name = "normal_only"
    description = "the paper's walls: only the wall-normal part of the corrector term (Fig. 4)"
    project = staticmethod(project_normal)
