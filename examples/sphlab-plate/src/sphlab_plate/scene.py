"""A plate started at t = 0 and stopped at t_stop under fluid at rest (Stokes' first problem
run forward and then switched off).

The fluid's velocity is the superposition of two Rayleigh solutions (linearity of the
diffusion equation u_t = nu u_yy with u(0, t) the plate's velocity):

    u(y, t) = U [erfc(y / (2 sqrt(nu t))) - H(t - t_stop) erfc(y / (2 sqrt(nu (t - t_stop))))].

After the stop the plate takes momentum back out of the fluid: the layer's maximum leaves the
wall, which a single erfc cannot fit, so the fit below tests a scheme's viscosity on a profile
the Rayleigh flow never shows. Everything here uses sphlab's public scene contract: the
Rayleigh channel's walls (``Wall`` groups; the bottom one is the plate), its velocity law
``bottom_velocity(t0, t1)``, and ``measure(run)`` with the run's samples, nu and plugins.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field
from scipy.optimize import minimize_scalar
from scipy.special import erfc

from sphlab.scenes.rayleigh import Rayleigh, RayleighParams


class StoppedPlateParams(RayleighParams):
    t_stop: float = Field(100.0, gt=0, description="time at which the plate stops")


def stopped_plate_profile(y, t, nu, U, t_stop):
    """The exact velocity above the plate at time t (y from the no-slip plane)."""
    y = np.asarray(y, float)
    if t <= 0:
        return np.zeros_like(y)
    u = erfc(y / (2.0 * math.sqrt(nu * t)))
    if t > t_stop:
        u = u - erfc(y / (2.0 * math.sqrt(nu * (t - t_stop))))
    return U * u


class StoppedPlate(Rayleigh):
    name = "stopped_plate"
    description = "plate started at U at t = 0 and stopped at t_stop (two superposed Rayleigh flows)"
    Params = StoppedPlateParams
    default_t_end = 200.0
    default_sample_every = 20.0

    def bottom_velocity(self, t0, t1):
        """U over the steps that end in (0, t_stop], at rest before and after."""
        prm = self.params
        return (prm.u_wall if 0.0 < t1 <= prm.t_stop + 1e-9 else 0.0), 0.0

    def measure(self, run):
        """nu_eff: the viscosity whose exact profile fits every sample from ``fit_from`` on
        (least squares over y in [0, height)), with the fit's rms residual."""
        prm, warnings = self.params, []
        dt = run.plugins["scheme"].dt if "scheme" in run.plugins else None
        if dt and abs(prm.t_stop / dt - round(prm.t_stop / dt)) > 1e-6:
            warnings.append(f"t_stop = {prm.t_stop:g} is not a multiple of dt = {dt:g}: the plate "
                            f"stops at the end of the step after it")
        used = [(t, y, u) for t, y, u in run.samples if t >= prm.fit_from]
        if not used or run.nu <= 0:
            return {"warnings": warnings + ["no nu_eff: no sample in the fit window, or inviscid"]}

        def rms(nu):
            res = [u - stopped_plate_profile(y, t, nu, prm.u_wall, prm.t_stop) for t, y, u in used]
            return float(np.sqrt(np.nanmean(np.concatenate(res) ** 2)))

        fit = minimize_scalar(rms, bounds=(1e-3 * run.nu, 20.0 * run.nu), method="bounded",
                              options={"xatol": 1e-6 * run.nu})
        out = {"nu_eff": fit.x, "nu_eff_ratio": fit.x / run.nu, "nu_excess": fit.x - run.nu,
               "fit_rms": fit.fun, "rms_at_nu": rms(run.nu), "warnings": warnings}
        if fit.fun > prm.fit_max_rms:
            out.update(nu_eff=None, nu_eff_ratio=None, nu_excess=None,
                       nu_eff_flag=f"not diffusive: the fit misses the profile by "
                                   f"{fit.fun:.3g} U > scene.fit_max_rms = {prm.fit_max_rms:g}")
        return out
