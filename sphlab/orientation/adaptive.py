"""Axes along a smoothed local mean flow behind a dead band: a strategy that asks nothing of
the scene (issue 14's flow-agnostic strategy; measured in docs/results.md).

* The axis follows the mean velocity u_bar of :mod:`sphlab.orientation.mean_flow` averaged over
  the kernel disc ``smoothing_passes`` times (mod pi, blended with the previous axis at the rest
  speed eps), and turns only by what exceeds ``dead_band_deg``, at most ``max_turn_deg`` a
  step. The corrector's velocity noise (a few per cent of U, a degree or two of direction) then
  never turns an axis in a steady straight flow, which keeps every particle's G the same there,
  as the fixed axis does where it is best (the parabolic channel).
* Before the band, each axis turns with its streamline (``corotate``): by dt times the turning
  rate of the smoothed flow's path, kappa |u_bar| = (u_bar x (L u_bar)) / (|u_bar|^2 + eps^2),
  L the renormalised gradient of u_bar (:mod:`sphlab.orientation.shear`). A steady flow's
  streamlines are its paths, so in a curved flow (the annulus: |u| / r, the orbit's angular
  velocity) the axis keeps its place inside the band instead of trailing a band behind; in a
  straight flow, sheared or not, the rate is zero (a material line along the axis would turn
  in a shear instead, and is not used).
* The rest speed eps is the larger of a fraction of the fluid's current rms speed (no
  reference speed U) and ``noise_rest`` times the local rms of v - u_bar (one kernel disc): a
  mean flow that its own neighbourhood's velocity noise could fake is no direction. Where a
  flow starts from rest (the Rayleigh flow's front, where u ~ 0.05 U carries noise of 0.03 U)
  the axes then keep their previous angle instead of taking the noise's and holding it.
* Optionally (``flatten_by_speed``) each kernel's flattening is scaled by the strength of its
  direction, f_a = s_a f with s_a -> u_bar_a^2 / (u_bar_a^2 + eps^2), at most
  ``max_flatten_step`` a step (flattening a kernel at fixed positions changes the density, as
  turning it does): circular where the flow stops. Off by default: it made the channel worse
  (the near-wall fluid then carries the circular kernel's viscosity).

Measured (docs/flow_agnostic/, docs/results.md "Open problems of the elliptic kernel"; means
over seeds 0-2, t = 400): nu_num (the 1-D diffusion fit) of the parabolic channel (f = 0.4)
0.0196 against the fixed axis's 0.0189, of the annulus (f = 0.6) 0.0070 against the analytic
axes' 0.0071; the Rayleigh flow (f = 0.6, h = 1.3) nu_eff / nu by the free erfc fit 1.058
against the fixed axis's 1.051. Without the two
additions (sphlab <= 0.6, seed 0): 0.0235, 0.0122 and, at h = spacing, no diffusion profile.
"""

from __future__ import annotations

import math
from typing import Literal

import numba as nb
import numpy as np
from pydantic import Field

from . import Orientation
from .mean_flow import mean_flow_of, mean_velocity
from .shear import velocity_gradient
from .velocity import RestSpeedParams, TurnLimited, blend_axis


class AdaptiveParams(RestSpeedParams):
    # Mean speeds around eps = rest_speed x (the rms speed now) make the kernel half as flat
    # as configured: a tenth of the rms speed keeps the ellipse wherever the flow is a flow.
    rest_speed: float = Field(0.1, gt=0, description="mean speed at which the kernel is half as "
                                                     "flat (units of rest_speed_of), at least")
    rest_speed_of: Literal["reference", "current"] = Field(
        "current", description="rest_speed in units of: current (rms speed, no scene knowledge) "
                               "or reference (U)")
    max_flatten_step: float = Field(0.02, gt=0, le=1,
                                    description="largest change of a kernel's flattening "
                                                "fraction per step")
    # An axis turns only where the flow's direction is more than this from it, and then
    # follows it this far behind: the corrector's velocity noise (a few per cent of U, so a
    # degree or two of direction) then never turns an axis in a steady flow, and a straight
    # flow keeps every particle's G the same (the fixed axis, where it is the best choice).
    dead_band_deg: float = Field(6.0, ge=0, le=45,
                                 description="directions within this of the axis do not turn "
                                             "it (degrees)")
    smoothing_passes: int = Field(3, ge=1, le=16, description="kernel averages of the velocity "
                                                             "the axis follows (1: mean_flow's)")
    # Measured in the parabolic channel (f = 0.4, t = 400): nu_num 0.030 with and 0.023
    # without (fixed axes: 0.0185): a circular kernel near the walls costs more than the
    # axes' wobble there. Off by default; the per-particle flattening stays for who wants it.
    flatten_by_speed: bool = Field(False, description="scale each kernel's flattening by its "
                                                     "mean speed (circular where the flow stops)")
    # Turning with the streamline keeps a curved flow's axes inside the band: the annulus's
    # nu_num 0.0122 -> 0.0068 (f = 0.6, t = 400; the analytic axes 0.0069).
    corotate: bool = Field(True, description="turn each axis at the turning rate of the "
                                             "smoothed flow's streamline before the dead band")
    # 2: the mean of ~N neighbours' noise is ~sigma / sqrt(N), so a mean flow below 2 sigma is
    # mostly noise near a flow's front. Measured (Rayleigh, f = 0.6, h = spacing, seed 0, with
    # the streamline turn): nu_eff / nu 0.843 at 0, 0.840 at 1, 0.915 at 2 (fixed axes 0.919);
    # without the turn and at 0, no diffusion profile.
    noise_rest: float = Field(2.0, ge=0, le=10,
                              description="a mean flow slower than this times the local rms of "
                                          "v - u_bar counts as rest (0: off)")


@nb.njit(cache=True)
def banded_axes(ux, uy, nf, eps2, use_prev, angle0, max_turn, band, theta):
    """Each axis towards the mean flow's (blended with the rest direction at eps2[a]), turning
    only by what exceeds ``band`` and by at most ``max_turn`` a step, the shorter way round mod
    pi."""
    for a in range(nf):
        prev = theta[a]
        c2 = ux[a] * ux[a] - uy[a] * uy[a]
        s2 = 2.0 * ux[a] * uy[a]
        d = blend_axis(c2, s2, eps2[a], prev if use_prev else angle0) - prev
        d -= math.pi * math.floor(d / math.pi + 0.5)
        turn = max(abs(d) - band, 0.0)
        t = prev + math.copysign(min(turn, max_turn), d)
        theta[a] = t - math.pi * math.floor(t / math.pi + 0.5)


@nb.njit(cache=True, parallel=True)
def corotated_axes(x, y, ux, uy, m, rho, kind, noslip, table, counts, period, nf, radius, eps2,
                   dt, theta):
    """Each axis turned by dt times its streamline's turning rate in the flow (ux, uy):
    (u x (L u)) / (|u|^2 + eps2[a]), L the renormalised gradient of (ux, uy) at a; for a
    steady flow kappa |u|, kappa the path's curvature."""
    s = 2.0 / radius
    for a in nb.prange(nf):
        l00, l01, l10, l11 = velocity_gradient(a, x, y, ux, uy, m, rho, kind, noslip, table,
                                               counts, period, s)
        u, v = ux[a], uy[a]
        den = u * u + v * v + eps2[a]
        if den == 0.0:  # a fluid exactly at rest whose rest speed is its own: no turn
            continue
        t = theta[a] + dt * (u * (l10 * u + l11 * v) - v * (l00 * u + l01 * v)) / den
        theta[a] = t - math.pi * math.floor(t / math.pi + 0.5)


def local_variance(state, mean=None) -> np.ndarray:
    """<|v - v_bar|^2> over each fluid particle's disc, with mean_flow's weights and partners
    (v_bar the one-pass mean velocity, ``mean`` if given)."""
    p, k, nf = state.p, state.kernel, state.nf
    ux, uy = mean if mean is not None else mean_flow_of(state, 1)
    sq = p.vx * p.vx + p.vy * p.vy
    mean_sq, unused = np.empty(nf), np.empty(nf)
    mean_velocity(p.x, p.y, sq, np.zeros_like(sq), p.m, p.rho, p.kind, p.noslip, state.nl.table,
                  state.nl.counts, state.period, nf, k.support * k.params.h, mean_sq, unused)
    return np.maximum(mean_sq - ux * ux - uy * uy, 0.0)


def flattening_target(ux, uy, eps2):
    """u^2 / (u^2 + eps^2), and 0 where both vanish (fluid at rest, no rest speed)."""
    s2 = ux * ux + uy * uy
    den = s2 + eps2
    return np.divide(s2, den, out=np.zeros_like(s2), where=den > 0)


class AdaptiveOrientation(TurnLimited, Orientation):
    """Mean-flow axes behind a dead band; optionally per-particle flattening s_a f."""

    name = "adaptive"
    description = ("mean-flow axes from a 3x smoothed velocity, turning with the streamline "
                   "and beyond a dead band; "
                   "needs no scene knowledge (optionally flattening by the local speed)")
    Params = AdaptiveParams
    needs_neighbors = True
    sets_flattening = True

    def update(self, state) -> None:
        prm, nf = self.params, state.nf
        once = mean_flow_of(state, 1)  # the first smoothing pass, and the variance's mean
        ux, uy = mean_flow_of(state, prm.smoothing_passes - 1, start=once)
        eps2 = self.rest_speeds2(state, once)
        # the time since the last update: the turn is a rate times it (0 at the first update)
        elapsed, self._t_last = state.t - getattr(self, "_t_last", state.t), state.t
        if prm.corotate and elapsed > 0.0:
            p, k = state.p, state.kernel
            corotated_axes(p.x, p.y, np.concatenate([ux, p.vx[nf:]]),
                           np.concatenate([uy, p.vy[nf:]]), p.m, p.rho, p.kind, p.noslip,
                           state.nl.table, state.nl.counts, state.period, nf,
                           k.support * k.params.h, eps2, elapsed, p.theta)
        use_prev, angle0, turn = prm.rest()
        band = math.radians(prm.dead_band_deg) if prm.max_turn_deg is not None else 0.0
        banded_axes(ux, uy, nf, eps2, use_prev, angle0, turn, band, state.p.theta)
        if not prm.flatten_by_speed:
            return
        flat = state.flatten()
        target = flattening_target(ux, uy, eps2)
        step = prm.max_flatten_step if prm.max_turn_deg is not None else 1.0
        flat[:nf] += np.clip(target - flat[:nf], -step, step)

    def rest_speeds2(self, state, once) -> np.ndarray:
        """Each fluid particle's squared rest speed: the global one, or noise_rest times its
        neighbourhood's velocity fluctuation where that is larger (``once``: the one-pass mean
        velocity)."""
        prm = self.params
        eps2 = np.full(state.nf, prm.rest_speed2(state))
        if prm.noise_rest > 0.0:
            np.maximum(eps2, prm.noise_rest ** 2 * local_variance(state, once), out=eps2)
        return eps2
