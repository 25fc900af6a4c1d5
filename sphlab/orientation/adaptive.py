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

* ``follow: gradient`` takes the smoothed flow's slip direction instead, the principal axis of
  h^2 L L^T (L its renormalised gradient, as the ``shear`` strategy reads it; ASPH reads the
  kernel's shape from L too: Shapiro et al. 1996, ApJS 103, 269; Owen et al. 1998, ApJS 116,
  155). A uniform boost changes the mean flow's direction everywhere and L nowhere, so these
  axes do not depend on the frame; the velocity axes do. It has no streamline turn (that rate
  needs the velocity: ``corotate`` is ignored), and its rest speeds are spreads of velocity
  across h: rest_speed times U, or rest_speed^2 times the fluid's mean slip strength
  h^2 (sigma_1^2 - sigma_2^2) now, and the local noise as above.

The measurements that set the defaults, and the comparison of both ``follow`` modes on flows
that set none of them: docs/results.md, "The flattening factor f and the orientation".
"""

from __future__ import annotations

import math
from typing import Literal

import numba as nb
import numpy as np
from pydantic import Field

from . import Orientation
from .mean_flow import mean_flow_of, mean_velocity
from .shear import slip_tensors, velocity_gradient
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
    # The mean flow's direction changes under a uniform boost (every axis turns along it), its
    # gradient does not: ``gradient`` takes the smoothed flow's slip direction, the principal
    # axis of L L^T (the ``shear`` strategy's), with the rest speeds measured as h |L| (the
    # smoothed velocity's spread across h) and no streamline turn, which needs the velocity.
    # Its local rest speed (noise_rest) still counts a shear's own spread over the kernel disc
    # as noise: the axes then lag towards their previous angle (2.5 degrees, median, in a
    # test shear turned 4.4 degrees from them); noise_rest: 0 removes that lag.
    follow: Literal["velocity", "gradient"] = Field(
        "velocity", description="velocity: along the smoothed mean flow; gradient: along its "
                                "slip direction (frame independent)")


@nb.njit(cache=True, inline="always")
def banded_turn(c2, s2, eps2, prev, use_prev, angle0, max_turn, band):
    """The axis ``prev`` towards the direction of (c2, s2) (blended with the rest direction at
    eps2), turned only by what exceeds ``band`` and by at most ``max_turn``, the shorter way
    round mod pi."""
    d = blend_axis(c2, s2, eps2, prev if use_prev else angle0) - prev
    d -= math.pi * math.floor(d / math.pi + 0.5)
    turn = max(abs(d) - band, 0.0)
    t = prev + math.copysign(min(turn, max_turn), d)
    return t - math.pi * math.floor(t / math.pi + 0.5)


@nb.njit(cache=True)
def banded_axes(ux, uy, nf, eps2, use_prev, angle0, max_turn, band, theta):
    """Each axis towards the mean flow's direction, behind the dead band."""
    for a in range(nf):
        theta[a] = banded_turn(ux[a] * ux[a] - uy[a] * uy[a], 2.0 * ux[a] * uy[a], eps2[a],
                               theta[a], use_prev, angle0, max_turn, band)


@nb.njit(cache=True)
def banded_tensor_axes(c2, s2, nf, eps2, use_prev, angle0, max_turn, band, theta):
    """Each axis towards the direction of a doubled-angle tensor (c2, s2), behind the band."""
    for a in range(nf):
        theta[a] = banded_turn(c2[a], s2[a], eps2[a], theta[a], use_prev, angle0, max_turn,
                               band)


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


def flattening_target(s2, eps2):
    """s^2 / (s^2 + eps^2) of a direction's strength s^2 (the mean speed squared, or the slip
    tensor's), and 0 where both vanish (fluid at rest, no rest speed)."""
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
        use_prev, angle0, turn = prm.rest()
        band = math.radians(prm.dead_band_deg) if prm.max_turn_deg is not None else 0.0
        theta = state.p.theta
        if prm.follow == "gradient":
            c2, s2 = self.slip(state, ux, uy)
            strength = np.hypot(c2, s2)
            eps2 = self.rest_speeds2(state, once, strength)
            banded_tensor_axes(c2, s2, nf, eps2, use_prev, angle0, turn, band, theta)
        else:
            eps2 = self.rest_speeds2(state, once)
            self.corotate(state, ux, uy, eps2)
            banded_axes(ux, uy, nf, eps2, use_prev, angle0, turn, band, theta)
            strength = ux * ux + uy * uy
        if not prm.flatten_by_speed:
            return
        flat = state.flatten()
        target = flattening_target(strength, eps2)
        step = prm.max_flatten_step if prm.max_turn_deg is not None else 1.0
        flat[:nf] += np.clip(target - flat[:nf], -step, step)

    def corotate(self, state, ux, uy, eps2) -> None:
        """Each axis turned with its streamline over the time since the last update."""
        # the time since the last update: the turn is a rate times it (0 at the first update)
        elapsed, self._t_last = state.t - getattr(self, "_t_last", state.t), state.t
        if not (self.params.corotate and elapsed > 0.0):
            return
        p, k, nf = state.p, state.kernel, state.nf
        corotated_axes(p.x, p.y, np.concatenate([ux, p.vx[nf:]]),
                       np.concatenate([uy, p.vy[nf:]]), p.m, p.rho, p.kind, p.noslip,
                       state.nl.table, state.nl.counts, state.period, nf,
                       k.support * k.params.h, eps2, elapsed, p.theta)

    @staticmethod
    def slip(state, ux, uy):
        """The doubled-angle slip tensor h^2 L L^T of the smoothed flow (ux, uy) (walls: their
        own velocities) at every fluid particle."""
        p, k, nf = state.p, state.kernel, state.nf
        c2, s2 = np.empty(nf), np.empty(nf)
        slip_tensors(p.x, p.y, np.concatenate([ux, p.vx[nf:]]), np.concatenate([uy, p.vy[nf:]]),
                     p.m, p.rho, p.kind, p.noslip, state.nl.table, state.nl.counts,
                     state.period, nf, k.support * k.params.h, k.params.h, c2, s2)
        return c2, s2

    def rest_speeds2(self, state, once, strength=None) -> np.ndarray:
        """Each fluid particle's squared rest speed: the global one, or noise_rest times its
        neighbourhood's velocity fluctuation where that is larger (``once``: the one-pass mean
        velocity). With ``strength`` (the slip tensor's, a squared speed) the global one is
        (rest_speed U)^2, or rest_speed^2 times the fluid's mean strength now: no velocity
        enters it."""
        prm, nf = self.params, state.nf
        if strength is None:
            eps2 = np.full(nf, prm.rest_speed2(state))
        elif prm.rest_speed_of == "reference":
            eps2 = np.full(nf, (prm.rest_speed * state.scene.reference_speed()) ** 2)
        else:
            eps2 = np.full(nf, prm.rest_speed ** 2 * float(np.mean(strength)) if nf else 0.0)
        if prm.noise_rest > 0.0:
            np.maximum(eps2, prm.noise_rest ** 2 * local_variance(state, once), out=eps2)
        return eps2
