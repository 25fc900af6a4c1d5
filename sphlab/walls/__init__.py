"""Wall models: how a fluid particle feels the density correction from a wall particle.

A wall model contributes one compiled function, ``project(cx, cy, nx, ny) -> (cx, cy)``, applied
to each fluid-wall term of the velocity corrector (paper Eq. 4); (nx, ny) is the wall particle's
unit normal. Which walls are slip or no-slip is the scene's business, not the wall model's.
"""

from typing import ClassVar

from ..registry import Plugin


class WallModel(Plugin):
    family = "wall_model"
    project: ClassVar = None  # numba dispatcher
