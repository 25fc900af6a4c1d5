"""The stability monitor: a run that blows up or turns noisy ends cleanly with a reason.

Cheap checks (non-finite values, runaway speed, the density error of the last corrector
iteration) run every step; the ones that need a profile (particles through walls, profile noise)
run at every sample. After the measures, a viscous flow whose layers no longer exchange
momentum (every viscosity estimate far below nu) is 'decoupled': it ran, but it is no flow.
"""

from __future__ import annotations

import re

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from .errors import Unstable

# The metrics a scene reports as nu_estimate / nu (nu_eff_ratio, nu_delta_ratio, ...).
VISCOSITY_RATIO = re.compile(r"^nu_[a-z_]*ratio[a-z_]*$")


class MonitorParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    # Largest fluid speed allowed, in units of the scene's reference speed.
    max_speed: float = Field(5.0, gt=0)
    # Largest mean |rho - rho0| / rho0 over the fluid at a sample.
    max_density_error: float = Field(0.1, gt=0)
    # Fluid particles allowed through the walls (counted at each sample).
    max_escaped: int = Field(0, ge=0)
    # Profile noise: rms second difference of the sampled profile / sqrt(6), over U.
    max_noise: float = Field(0.05, gt=0)
    # A viscous flow whose every viscosity estimate is below this fraction of nu is
    # 'decoupled' (the minor axis of a flattened kernel no longer reaches the next layer).
    min_viscosity_ratio: float = Field(0.2, ge=0)


def monitor_params(given: MonitorParams, scene) -> MonitorParams:
    """The bounds a run is monitored with: the scene's ``monitor_defaults`` for its own flow,
    under every bound the config sets itself (``run.monitor``)."""
    own = {k: v for k, v in scene.monitor_defaults.items() if k not in given.model_fields_set}
    return given.model_copy(update=own) if own else given


def profile_noise(u: np.ndarray, U: float) -> float:
    """Estimate of bin-to-bin noise: white noise of std s gives second differences of std s sqrt(6)."""
    u = u[np.isfinite(u)]
    if u.size < 3:
        return 0.0
    d2 = u[2:] - 2 * u[1:-1] + u[:-2]
    return float(np.sqrt(np.mean(d2 * d2) / 6.0) / U)


class StabilityMonitor:
    def __init__(self, params: MonitorParams, speed_ref: float, rho0: float = 1.0):
        self.params = params
        self.vmax = params.max_speed * speed_ref
        self.U = speed_ref
        self.rho0 = rho0  # the scheme's target density, known once it is prepared

    def every_step(self, st) -> None:
        fx, fy = st.scene.frame()  # speeds in the frame the flow is set in
        vx, vy = st.p.vx[: st.nf] - fx, st.p.vy[: st.nf] - fy
        v2 = float(np.max(vx * vx + vy * vy)) if st.nf else 0.0
        if not np.isfinite(v2) or not np.all(np.isfinite(st.p.x[: st.nf])):
            raise Unstable(f"non-finite velocity or position at step {st.step} (t = {st.t:g})")
        if v2 > self.vmax * self.vmax:
            raise Unstable(f"speed {np.sqrt(v2):.3g} exceeds {self.vmax:.3g} at step {st.step} "
                           f"(t = {st.t:g})")
        err = float(np.mean(np.abs(st.p.rho[: st.nf] - self.rho0))) / self.rho0
        if not err <= self.params.max_density_error:
            raise Unstable(f"mean density error {err:.3g} exceeds "
                           f"{self.params.max_density_error:g} at step {st.step} (t = {st.t:g})")

    def at_sample(self, st, row: dict) -> None:
        p = self.params
        if row["escaped"] > p.max_escaped:
            raise Unstable(f"{row['escaped']} fluid particles crossed a wall by t = {st.t:g}")
        if row["noise"] > p.max_noise:
            raise Unstable(f"profile noise {row['noise']:.3g} exceeds {p.max_noise:g} at t = {st.t:g}")

    def decoupled(self, metrics: dict) -> str:
        """Why a finished run is no flow, or '': every viscosity estimate it has (a metric
        nu_*ratio*) below ``min_viscosity_ratio``, with none of them above."""
        ratios = {k: v for k, v in metrics.items() if VISCOSITY_RATIO.match(k)
                  and isinstance(v, float) and np.isfinite(v)}
        bound = self.params.min_viscosity_ratio
        if not ratios or max(ratios.values()) >= bound:
            return ""
        shown = ", ".join(f"{k} {v:.2g}" for k, v in sorted(ratios.items()))
        return (f"decoupled: every viscosity estimate is below {bound:g} nu ({shown}): the "
                f"particle layers no longer exchange momentum")
