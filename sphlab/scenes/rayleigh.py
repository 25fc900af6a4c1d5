"""Rayleigh flow, Stokes' first problem (paper Sec. 3.3, Figs. 11-13).

Fluid at rest above a no-slip plate that moves at U from t = 0; a slip plate on top, far enough
away that the boundary layer does not reach it over the run. Theory:
u(y, t) = U erfc(y / (2 sqrt(nu t))), and the paper's thickness delta(0.01 U) = 3.6428 sqrt(nu t).

Four estimators of the viscosity the run has, each under its own name (docs/results.md says
which one every table uses), each with nu_eff / nu (``*_ratio``) and nu_eff - nu (``*_excess``):

    nu_eff, nu_eff_ratio, nu_excess          erfc fit, no-slip plane fitted (``wall_offset``,
                                             in particle spacings from the wall surface)
    nu_eff_fixed_offset, ..._fixed_offset    erfc fit, no-slip plane at the wall surface
    nu_delta, nu_delta_ratio, ...            the paper's delta(0.01 U) at the last sample
    nu_flux, nu_flux_ratio, ...              momentum flux through planes in the fluid, which
                                             needs no wall position (and its inner and outer
                                             halves: nu_flux_ratio_inner, nu_flux_ratio_outer)

A profile that the free erfc fit misses by more than ``fit_max_rms`` is no diffusion profile (a
shear band, a noisy profile): both erfc numbers are null and ``nu_eff_flag`` /
``nu_eff_fixed_offset_flag`` say why; a surface fit that misfits a profile the free fit reads
keeps its number, with a warning that the no-slip plane lies elsewhere. What
a run cannot measure (no sample in the fit window, a layer too thin for delta, a layer that
reached the lid) is named in ``warnings``.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ..diagnostics import fits
from .channel import ChannelParams, ChannelScene

DELTA_COEF = 3.6428  # delta(0.01 U) = 2 erfcinv(0.01) sqrt(nu t)
# delta below this many spacings is read off two or three bins: no viscosity
MIN_DELTA_SPACINGS = 3.0


class RayleighParams(ChannelParams):
    u_wall: float = Field(1.0, gt=0, description="velocity U of the bottom plate from t = 0")
    # The fit ignores samples before this time, while the layer is thinner than ~2 spacings.
    fit_from: float = Field(25.0, ge=0, description="earliest sample used by the erfc fit")
    # A well-resolved erfc profile fits to 0.003-0.012 U; shear bands and noisy profiles
    # (h = spacing, f >= 0.5) to 0.02-0.06 U (docs/results.md, "estimators").
    fit_max_rms: float = Field(0.015, gt=0, description="largest erfc-fit rms (U) read as nu")


def with_ratio(out: dict, name: str, value, nu: float, ratio: str, excess: str) -> None:
    """out[name] = value, out[ratio] = value / nu, out[excess] = value - nu (None if no value)."""
    ok = value is not None and np.isfinite(value)
    out[name] = float(value) if ok else None
    out[ratio] = float(value) / nu if ok else None
    out[excess] = float(value) - nu if ok else None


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

    def bottom_velocity(self, t0, t1):
        """The plate: at rest until t = 0, then at u_wall along x (Stokes' first problem)."""
        return (self.params.u_wall if t1 > 0 else 0.0), 0.0

    def measure(self, run):
        samples, nu = run.samples, run.nu
        prm = self.params
        if nu <= 0:
            return {"warnings": ["no effective viscosity: the fluid is inviscid (viscosity.nu = 0)"]}
        start = max(prm.fit_from, 1e-12) * (1.0 - 1e-9)  # a sample at 24.99999... is at 25
        use = [s for s in samples if s[0] >= start]
        if not use:
            last = samples[-1][0] if samples else 0.0
            return {"nu": nu, "warnings": [
                f"no sample at t >= scene.fit_from = {prm.fit_from:g} (the last is at "
                f"t = {last:g}): no erfc fit, delta or flux estimate; raise run.t_end"]}
        y = use[0][1]
        times = np.array([s[0] for s in use])
        profiles = np.array([s[2] for s in use])
        out, warnings = {"nu": nu}, []
        self._erfc_estimates(out, warnings, y, times, profiles, nu)
        self._delta_estimate(out, warnings, y, use[-1], nu)
        flux = fits.momentum_flux_nu(y, times, profiles)
        with_ratio(out, "nu_flux", flux["nu"], nu, "nu_flux_ratio", "nu_flux_excess")
        out["nu_flux_ratio_inner"] = flux["nu_inner"] / nu if flux["n_planes"] else None
        out["nu_flux_ratio_outer"] = flux["nu_outer"] / nu if flux["n_planes"] else None
        if not flux["n_planes"] or times.size < 2:
            warnings.append("no momentum-flux estimate: it needs two samples with a gradient")
        if np.nanmax(np.abs(profiles[-1][-2:])) > 0.01 * prm.u_wall:
            warnings.append(f"the layer reached the slip lid by t = {times[-1]:g} (u > 0.01 U in "
                            f"the top bins): every estimate assumes an unbounded fluid; raise "
                            f"scene.height")
        out["warnings"] = warnings
        return out

    def _erfc_estimates(self, out, warnings, y, times, profiles, nu) -> None:
        """Both erfc fits. The free fit decides whether the profile is a diffusion profile at
        all; the surface fit of a diffusion profile whose plane lies elsewhere misfits too,
        and keeps its number with a warning that says where the plane is."""
        prm, dy = self.params, self._grid()[3]
        U = prm.u_wall
        free = fits.fit_erfc(y, times, profiles, U)
        fixed = fits.fit_erfc(y, times, profiles, U, wall_offset=0.0)
        out["fit_rms"], out["fit_rms_fixed_offset"] = free["rms"], fixed["rms"]
        good = bool(np.isfinite(free["rms"]) and free["rms"] <= prm.fit_max_rms * U)
        for suffix, fit in (("", free), ("_fixed_offset", fixed)):
            with_ratio(out, "nu_eff" + suffix, fit["nu_eff"] if good else None, nu,
                       "nu_eff_ratio" + suffix, "nu_excess" + suffix)
        out["wall_offset"] = free["wall_offset"] / dy if good else None
        if not good:
            out["nu_eff_flag"] = out["nu_eff_fixed_offset_flag"] = "not diffusive"
            warnings.append(f"nu_eff, nu_eff_fixed_offset: not given: the erfc fit's rms "
                            f"residual {free['rms']:.3g} U exceeds scene.fit_max_rms = "
                            f"{prm.fit_max_rms:g} U: the profile is not diffusive (a shear "
                            f"band or a noisy profile)")
        elif fixed["rms"] > prm.fit_max_rms * U:
            warnings.append(f"nu_eff_fixed_offset: the erfc with its no-slip plane at the wall "
                            f"surface misfits (rms {fixed['rms']:.3g} U): the fitted plane is "
                            f"{out['wall_offset']:.2g} spacings from the surface")

    def _delta_estimate(self, out, warnings, y, last, nu) -> None:
        t_last, _, u_last = last
        dy = self._grid()[3]
        delta = fits.delta_thickness(y, u_last, self.params.u_wall)
        out["delta"] = delta if np.isfinite(delta) else None
        out["delta_theory"] = float(DELTA_COEF * np.sqrt(nu * t_last))
        value = None
        if not np.isfinite(delta):
            warnings.append(f"no delta(0.01 U) at t = {t_last:g}: the profile never falls to "
                            f"0.01 U below the lid; raise scene.height")
            out["nu_delta_flag"] = "layer reaches lid"
        elif delta < MIN_DELTA_SPACINGS * dy:
            warnings.append(f"no delta(0.01 U) estimate: the layer is {delta / dy:.2g} spacings "
                            f"thick at t = {t_last:g}, below {MIN_DELTA_SPACINGS:g}; raise "
                            f"run.t_end or viscosity.nu")
            out["nu_delta_flag"] = "layer too thin"
        else:
            value = fits.nu_from_delta(delta, t_last)
        with_ratio(out, "nu_delta", value, nu, "nu_delta_ratio", "nu_delta_excess")
