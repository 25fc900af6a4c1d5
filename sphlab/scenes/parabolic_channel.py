"""Inviscid parabolic flow between slip plates (paper Sec. 3.2, Figs. 9-10).

u0(y) = C1 y^2 + C2 y with C1 = -2.84e-3, C2 = 1.07e-1: zero at both walls of the 37.68-high
channel, 1.008 at the centre. An inviscid fluid keeps it; numerical viscosity diffuses it as
u_t = nu_num u_yy with du/dy = 0 at the slip walls, and nu_num is fitted to that.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ..diagnostics import diffusion
from .channel import ChannelParams, ChannelScene


# A change of the profile's mean velocity beyond this is more than the binning's round-off.
MAX_MOMENTUM_DRIFT = 0.005


class ParabolicParams(ChannelParams):
    c1: float = Field(-2.84e-3, description="C1 of u0 = C1 y^2 + C2 y")
    c2: float = Field(1.07e-1, description="C2 of u0 = C1 y^2 + C2 y")
    # Diffusion fits the channel's profiles to 0.01-0.035 U; noisy ones (flow-following axes
    # at f >= 0.4) to 0.04-0.1 U.
    fit_max_rms: float = Field(0.05, gt=0, description="largest nu_num fit rms (U) read as nu")


class ParabolicChannel(ChannelScene):
    name = "parabolic_channel"
    description = "inviscid parabolic flow between slip plates (paper Figs. 9-10)"
    Params = ParabolicParams
    default_t_end = 2400.0
    default_sample_every = 120.0
    paper_figure = "Fig. 10"

    def u0(self, y):
        return self.params.c1 * y * y + self.params.c2 * y

    def reference_speed(self) -> float:
        return float(self.params.c2 ** 2 / (4 * abs(self.params.c1)))

    def initial_velocity(self, p, nf):
        p.vx[:nf] = self.u0(p.y[:nf])
        p.vy[:nf] = 0.0

    def measure(self, run):
        samples = run.samples
        y = samples[0][1]
        u_init = self.u0(y)
        times = np.array([s[0] for s in samples[1:]])
        profiles = np.array([s[2] for s in samples[1:]])
        fit = diffusion.fit_nu(diffusion.channel, y, u_init, times, profiles,
                               0.0, self.params.height)
        u_end = samples[-1][2]
        # 1-D diffusion between slip walls conserves the mean velocity; a wall that drags the
        # flow changes it, and the fit then reads the drag as viscosity.
        drift = float(np.nanmean(u_end) / np.nanmean(samples[0][2]) - 1.0)
        nu_metrics, warnings = diffusion.judged(fit, self.params.fit_max_rms, self.reference_speed())
        if abs(drift) > MAX_MOMENTUM_DRIFT:
            warnings.append(f"nu_num: the mean velocity changed by {100 * drift:.2g} % over the "
                            f"run, which diffusion between slip walls cannot do: nu_num also "
                            f"absorbs a wall drag")
        return {
            **nu_metrics,
            "velocity_retention": float(np.nanmax(u_end) / np.nanmax(samples[0][2])),
            "profile_momentum_drift": drift,
            "warnings": warnings,
        }
