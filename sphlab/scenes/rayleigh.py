"""Rayleigh flow, Stokes' first problem (paper Sec. 3.3, Figs. 11-13).

Fluid at rest above a no-slip plate that moves at U from t = 0; a slip plate on top, far enough
away that the boundary layer does not reach it over the run. Theory:
u(y, t) = U erfc(y / (2 sqrt(nu t))), and the paper's thickness delta(0.01 U) = 3.6428 sqrt(nu t).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ..diagnostics import fits
from .channel import ChannelParams, ChannelScene


class RayleighParams(ChannelParams):
    u_wall: float = Field(1.0, gt=0, description="velocity U of the bottom plate from t = 0")
    # The fit ignores samples before this time, while the layer is thinner than ~2 spacings.
    fit_from: float = Field(25.0, ge=0, description="earliest sample used by the erfc fit")


class Rayleigh(ChannelScene):
    name = "rayleigh"
    description = "Stokes' first problem: plate started at U under fluid at rest (Figs. 11-13)"
    Params = RayleighParams
    bottom_noslip = True
    default_t_end = 250.0  # step 1000 at dt = 0.25
    default_sample_every = 25.0
    paper_figure = "Figs. 12-13"

    def reference_speed(self) -> float:
        return self.params.u_wall

    def set_walls(self, st, t):
        nf, nb = st.nf, self._n_bottom
        st.p.vx[nf:nf + nb] = self.params.u_wall if t > 0 else 0.0

    def measure(self, samples, nu):
        U = self.params.u_wall
        use = [s for s in samples if s[0] >= max(self.params.fit_from, 1e-12)]
        if not use or nu <= 0:
            return {}
        y = use[0][1]
        times = np.array([s[0] for s in use])
        profiles = np.array([s[2] for s in use])
        free = fits.fit_erfc(y, times, profiles, U)
        fixed = fits.fit_erfc(y, times, profiles, U, wall_offset=0.0)
        t_last, _, u_last = use[-1]
        delta = fits.delta_thickness(y, u_last, U)
        nu_delta = fits.nu_from_delta(delta, t_last)
        return {
            "nu": nu,
            "nu_eff": free["nu_eff"],
            "nu_eff_ratio": free["nu_eff"] / nu,
            "wall_offset": free["wall_offset"],
            "fit_rms": free["rms"],
            "nu_eff_fixed_offset": fixed["nu_eff"],
            "nu_eff_ratio_fixed_offset": fixed["nu_eff"] / nu,
            "delta": delta,
            "delta_theory": float(3.6428 * np.sqrt(nu * t_last)),
            "nu_delta": nu_delta,
            "nu_delta_ratio": nu_delta / nu,
        }
