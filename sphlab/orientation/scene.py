"""Orientation along the scene's analytic streamlines: an upper bound to compare against.

The scene gives the streamline direction of its reference flow at each position,
``scene.streamline_angle(x, y)`` (0 in the channels, azimuthal in the annulus). The axis
follows it whatever the particles do, so it is the best a flow-based strategy could hope for,
and it needs a scene that knows its answer: a config that pairs it with a scene that does not
override ``streamline_angle`` is refused before the run (:meth:`SceneOrientation.check`).
"""

from __future__ import annotations

import numpy as np

from ..scenes.base import Scene
from . import Orientation


def axis_mod_pi(theta):
    """Angles taken mod pi into (-pi/2, pi/2]: an ellipse's axis at theta and theta + pi is one."""
    return -(np.mod(np.pi / 2 - np.asarray(theta, float), np.pi) - np.pi / 2)


class SceneOrientation(Orientation):
    """Major axis along the scene's analytic streamline at each particle's position.

    At rest (the Rayleigh fluid before the plate starts) it is unchanged: the streamlines are
    the reference flow's, not the current velocity's (along x in the channels).
    """

    name = "scene"
    description = "major axis along the scene's analytic streamline (an upper bound)"

    def check(self, plugins: dict) -> list[str]:
        scene = plugins.get("scene")
        if scene is None or type(scene).streamline_angle is not Scene.streamline_angle:
            return []
        return [f"orientation.name: 'scene' needs the scene's analytic streamline direction, and "
                f"scene {scene.name!r} has none; use orientation 'mean_flow', 'velocity', "
                f"'shear' or 'fixed'"]

    def update(self, state) -> None:
        p, nf = state.p, state.nf
        p.theta[:nf] = axis_mod_pi(state.scene.streamline_angle(p.x[:nf], p.y[:nf]))
