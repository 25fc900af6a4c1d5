"""Inviscid uniform flow between slip plates (paper Sec. 3.1, Figs. 7-8).

u = U everywhere at t = 0 and nothing should change: any decay is the wall model's drag.
Conventional walls decay into a Poiseuille-like profile; normal-only walls keep it uniform.

``scene.frame_velocity`` Uf sets the same flow in a frame moving at -Uf: the fluid starts at
U + Uf and both slip walls move at Uf (sphlab/scenes/channel.py); the profile and every measure
are taken in the frame moving with the walls (vx - Uf), so a Galilean-invariant scheme reads the
same at every Uf (tests/test_galilean_channel.py; studies/galilean.yaml).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from .channel import ChannelParams, ChannelScene


class UniformChannelParams(ChannelParams):
    # The uniform initial velocity (the reference velocity of the normalisation).
    u0: float = Field(1.0, gt=0, description="initial uniform velocity U")


class UniformChannel(ChannelScene):
    name = "uniform_channel"
    description = "inviscid uniform flow between slip plates (paper Figs. 7-8)"
    Params = UniformChannelParams
    default_t_end = 500.0
    default_sample_every = 25.0
    paper_figure = "Fig. 8"
    boostable = True  # scene.frame_velocity: fluid and both walls moving at Uf along x

    def reference_speed(self) -> float:
        return self.params.u0

    def initial_velocity(self, p, nf):
        """u = U in the flow's frame: U + Uf (scene.frame_velocity) in the frame of the run."""
        p.vx[:nf] = self.params.u0 + self.frame()[0]
        p.vy[:nf] = 0.0

    def measure(self, run):
        # the samples are the profile in the flow's frame (ChannelScene.profile: vx - Uf)
        samples = run.samples
        (_, _, u0), (_, _, u1) = samples[0], samples[-1]
        U = self.params.u0
        return {
            "velocity_retention": float(np.nanmean(u1) / np.nanmean(u0)),
            "profile_rms_deviation": float(np.sqrt(np.nanmean((u1 - U) ** 2)) / U),
            "near_wall_retention": float(np.nanmean(u1[[0, -1]]) / U),
        }
