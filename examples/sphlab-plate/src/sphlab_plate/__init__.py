"""An example sphlab plugin distribution: a scene whose wall starts and stops
(:mod:`sphlab_plate.scene`) and a wall model with a parameter (:mod:`sphlab_plate.walls`)."""

from .scene import StoppedPlate
from .walls import PartialSlipWall

__all__ = ["PartialSlipWall", "StoppedPlate"]
