"""Weakly compressible SPH (WCSPH): the baseline that density homogenisation competes with.

Fluid particles a carry a density, a pressure from a stiff equation of state, and move by

    momentum    dv_a/dt = -sum_b m_b (p_a / rho_a^2 + p_b / rho_b^2) grad_a W_ab
                          + (viscous acceleration of the viscosity plugin) + (scene terms)
    density     summation   rho_a = sum_b m_b W_ab                         (the paper's Eq. 1)
                continuity  d rho_a/dt = sum_b m_b (v_a - v_b) . grad_a W_ab + D_a
    delta-SPH   D_a = delta h c sum_b (m_b / rho_b) 2 (rho_a - rho_b) r_ab . grad_a W_ab
                      / (|r_ab|^2 + eta^2)      (Molteni & Colagrossi 2009, CPC 180, 861)
    EOS         tait    p = (rho0 c^2 / gamma) [(rho / rho0)^gamma - 1]    (Monaghan 1994)
                linear  p = c^2 (rho - rho0)
                plus a uniform background pressure ``background * rho0 c^2``,

(Monaghan 1994, JCP 110, 399; Morris, Fox & Zhu 1997, JCP 136, 214). The speed of sound is
c = U / mach with U the scene's reference speed (its ``sound_speed_scale``, which a slow
viscous flow may raise), so density varies by about mach^2.

The summation density, the pressure force and the viscous term are the engine's passes
(st.passes: density_pass; pressure_pass with pt = p / rho^2 and c = 1; viscosity_pass with the
viscosity plugin's ``pair``), so walls, kernels and viscosity operators enter exactly as in
density homogenisation: in pair terms a wall particle has its own summation density (and the
pressure of it; with the continuity density the walls' is summed at every force evaluation) or
mirrors the fluid particle (rho_b := rho_a, p_b := p_a), as the wall model's ``wall_density``
says; a no-slip wall's particles carry the wall model's viscous velocities (ghosts, or the
wall's); every fluid-wall gradient passes through the wall model's ``project``. The
continuity pass here projects its fluid-wall gradients too, so that a wall's push and the
compression it causes use the same gradient, and a flow sliding along normal-only walls is not
compressed by the wall particles' corrugation (tests/test_wcsph.py; measured:
docs/decisions.md, "wcsph's continuity density at walls").

Time integration, kick-drift-kick (velocity Verlet), one force evaluation per step:

    v^(n+1/2) = v^n + dt/2 a^n
    continuity: rho^(n+1) = rho^n + dt R(x^n + dt/2 v^(n+1/2), v^(n+1/2))   (midpoint)
    x^(n+1)   = x^n + dt v^(n+1/2)
    summation:  rho^(n+1) = sum_b m_b W_ab at x^(n+1)
    v^(n+1)   = v^(n+1/2) + dt/2 a(x^(n+1), rho^(n+1), v^(n+1/2))

Updating rho in the drift, like a position, keeps the acoustic part a leapfrog (stable for
c dt / h below about 0.6; energy is conserved to O(dt^2)); the viscous term lags half a step
(first order in nu dt / h^2). The scene's predictor terms (the annulus's centripetal term) act
as accelerations in each kick. The acceleration of the step's end is kept for the next step's
first kick; prepare() and relax() discard it (run.py sets the initial velocity right after
relax), and whoever else changes the state between steps must call reset_acceleration().

Time-step bound (Monaghan 1992, ARAA 30, 543; Morris et al. 1997), h the smallest kernel axis
scale (the minor axis beta of an elliptic kernel, as anisotropic SPH takes the smallest
smoothing scale): dt <= 0.25 h / (c + U) (CFL), dt <= 0.125 h^2 / nu (viscous; with nu itself,
not a pairwise-scaled one such as the transformed operator's C_ab nu <= (alpha/beta) nu, for
which the CFL bound is the tighter one in practice). A config above either is refused
(UserError naming scheme.dt, the bound and its numbers) rather than clipped, so a run takes the
dt it was asked for. The force bound dt <= 0.25 sqrt(h / |a|max) depends on the flow: it is
checked on every force evaluation and ends the run as 'unstable', naming the bound.

Relaxation before t = 0: damped WCSPH at rest (walls still, no viscosity, summation density,
fluid velocities multiplied by 1 - relax_damping after each step), so that t = 0 starts from
this scheme's own equilibrium; the continuity density then starts from the summation density.
"""

from __future__ import annotations

from typing import Literal

import numba as nb
import numpy as np
from pydantic import Field, model_validator

from ..space import wrap
from . import SchemeParams
from .kdk import KickDriftKick

# The literature constants of the time-step bound (Monaghan 1992; Morris et al. 1997).
CFL = 0.25
VISCOUS = 0.125
# eta^2 / h^2 in the delta-SPH term's 1 / (|r|^2 + eta^2): eta = 0.1 h, the usual regulariser.
DELTA_ETA2 = 0.01


@nb.njit(cache=True)
def tait_pt(rho, rho0, c2, gamma, p_bg, n, pt):
    """pt_a = p_a / rho_a^2 with p = (rho0 c^2 / gamma) [(rho / rho0)^gamma - 1] + p_bg, a < n."""
    for a in range(n):
        p = c2 * rho0 / gamma * ((rho[a] / rho0) ** gamma - 1.0) + p_bg
        pt[a] = p / (rho[a] * rho[a])


@nb.njit(cache=True)
def linear_pt(rho, rho0, c2, gamma, p_bg, n, pt):
    """pt_a = p_a / rho_a^2 with p = c^2 (rho - rho0) + p_bg, a < n (gamma unused)."""
    for a in range(n):
        pt[a] = (c2 * (rho[a] - rho0) + p_bg) / (rho[a] * rho[a])


# eos parameter -> the compiled fill of p / rho^2 that the engine's pressure_pass takes.
EOS = {"tait": tait_pt, "linear": linear_pt}


def time_step_bounds(h: float, c: float, U: float, nu: float) -> dict[str, tuple[float, str]]:
    """The static bounds on dt, name -> (value, formula with its numbers)."""
    out = {"CFL": (CFL * h / (c + U),
                   f"{CFL} h / (c + U) with h = {h:g}, c = {c:g} (sound-speed scale / mach), "
                   f"U = {U:g}")}
    if nu > 0:
        out["viscous"] = (VISCOUS * h * h / nu, f"{VISCOUS} h^2 / nu with h = {h:g}, nu = {nu:g}")
    return out


class WCSPHParams(SchemeParams):
    # Time step (h/U). 0.02 is under the CFL bound 0.25 / 11 = 0.0227 of every built-in scene at
    # mach 0.1 (U ~ 1, h = 1); a dt above the bound is refused, not clipped.
    dt: float = Field(0.02, gt=0, description="time step (h/U); refused above the bound")
    # Target Mach number U / c: density varies ~ mach^2 = 1 %, the usual WCSPH compromise.
    mach: float = Field(0.1, gt=0, le=0.5, description="U / c, sets the speed of sound")
    # Tait is the common WCSPH choice; linear makes p = c^2 (rho - rho0), the form of the
    # density-homogenisation corrector, for a like-for-like comparison.
    eos: Literal["tait", "linear"] = Field("tait", description="equation of state")
    # Tait exponent: 7 for water (Batchelor 1967; Monaghan 1994).
    gamma: float = Field(7.0, ge=1, le=10, description="Tait exponent")
    # Continuity is what most WCSPH codes integrate; summation is the paper's Eq. 1.
    density: Literal["continuity", "summation"] = Field(
        "continuity", description="density: continuity or summation")
    # delta-SPH coefficient; 0.1 is Molteni & Colagrossi's value. Continuity density only:
    # left out, it is 0 with density: summation (see _delta_default).
    delta: float = Field(0.1, ge=0, le=1, description="delta-SPH density diffusion (0: off)")
    # Uniform background pressure in units of rho0 c^2. 0: it regularises the particles but
    # shifts the rows next to mirrored walls (0.05 moved the Rayleigh wall offset -0.56 -> -0.83).
    background: float = Field(0.0, ge=0, le=1, description="background pressure / (rho0 c^2)")
    # Damped steps at rest before t = 0; 400 steps of 0.02 are about two acoustic crossings of
    # the paper's 37.68-high channel at mach 0.1.
    relax_steps: int = Field(400, ge=0, description="damped relaxation steps before t = 0")
    # Fraction of the fluid velocity removed after each relaxation step (damping rate / dt).
    relax_damping: float = Field(0.05, gt=0, le=1, description="velocity damping per relax step")

    @model_validator(mode="before")
    @classmethod
    def _delta_default(cls, data):
        """``density: summation`` alone turns the default delta-SPH off rather than failing."""
        if isinstance(data, dict) and "delta" not in data and data.get("density") == "summation":
            data = {**data, "delta": 0.0}
        return data

    @model_validator(mode="after")
    def _delta_needs_continuity(self):
        if self.delta > 0 and self.density == "summation":
            raise ValueError("delta-SPH (delta > 0) diffuses the continuity density; with "
                             "density: summation set delta: 0")
        return self


class WCSPH(KickDriftKick):
    name = "wcsph"
    description = "weakly compressible SPH: stiff EOS, continuity or summation density, KDK"
    Params = WCSPHParams
    # Every kernel, wall model, viscosity operator, orientation and scene applies to WCSPH.
    incompatible = {}

    def time_step_bounds_for(self, scene, kernel, viscosity) -> dict[str, tuple[float, str]]:
        """CFL and viscous bounds with h the kernel's shortest axis scale."""
        U = scene.reference_speed()
        c = scene.sound_speed_scale(viscosity.nu) / self.params.mach
        return time_step_bounds(min(kernel.axes()), c, U, viscosity.nu)

    def prepare(self, st) -> None:
        super().prepare(st)  # h_mean is delta-SPH's h
        nf, n = st.nf, len(st.p)
        self.work = {key: np.zeros(n) for key in ("xs", "ys", "pt")}
        self.work.update({key: np.zeros(nf) for key in ("ax", "ay", "vax", "vay", "drho")})
        self._summing = False  # True while relaxing: density() sums in either mode
        self.summation_density(st, st.p.x, st.p.y)  # the continuity density starts from it

    def density(self, st, x, y) -> None:
        """The scheme's density into st.p.rho: summation (Eq. 1) at (x, y); with continuity the
        integrated density is the state itself, defined at the particles' own positions only."""
        if self.params.density == "continuity" and not self._summing:
            if x is not st.p.x or y is not st.p.y:
                raise ValueError("a continuity density exists only at the particles' positions")
            return
        self.summation_density(st, x, y)

    def forces(self, st, at_rest: bool) -> None:
        """a(x, rho, v) at the current state into work ax, ay (summation density first)."""
        prm, p, w, nf = self.params, st.p, self.work, st.nf
        self.begin_forces(st)
        own = st.wall_model.own_density
        if prm.density == "summation" or at_rest:
            self.summation_density(st, p.x, p.y)
        elif own:  # the walls' own density is their summation density, also with continuity
            st.engine.wall_density()
        c2 = self.c * self.c
        EOS[prm.eos](p.rho, self.rho0, c2, prm.gamma, prm.background * self.rho0 * c2,
                     len(p) if own else nf, w["pt"])
        st.engine.pressure_force(p.x, p.y, w["pt"], 1.0, w["ax"], w["ay"])
        if st.viscosity.active and not at_rest:
            vx, vy = st.wall_model.viscous_velocities(st)
            st.engine.viscous_acceleration(vx, vy, w["vax"], w["vay"])
            w["ax"] += w["vax"]
            w["ay"] += w["vay"]
        self.check_force_bound(st)
        self.fresh = True

    def _continuity(self, st, dt: float) -> None:
        """rho^(n+1) = rho^n + dt R at the midpoint positions, with the half-kicked velocities."""
        prm, p, w, nf = self.params, st.p, self.work, st.nf
        xs, ys = w["xs"], w["ys"]
        xs[:] = p.x + 0.5 * dt * p.vx
        ys[:] = p.y + 0.5 * dt * p.vy
        st.hold_walls(xs, ys)
        st.neighbors_at(xs, ys)
        h = self.h_mean
        st.engine.continuity_rate(xs, ys, prm.delta * h * self.c, DELTA_ETA2 * h * h, w["drho"])
        p.rho[:nf] += dt * w["drho"]

    def drift(self, st, dt: float, at_rest: bool) -> None:
        """The continuity density at the midpoint (not at rest: the relaxation sums), then
        x^(n+1) = x^n + dt v^(n+1/2) and the subclass's :meth:`after_drift`."""
        p = st.p
        if self.params.density == "continuity" and not at_rest:
            self._continuity(st, dt)
        p.x += dt * p.vx  # wall particles move with their wall's velocity
        p.y += dt * p.vy
        st.hold_walls(p.x, p.y)
        wrap(p.x, p.y, st.origin, st.period)
        self.after_drift(st, at_rest)

    def after_drift(self, st, at_rest: bool) -> None:
        """A subclass's correction of the drifted positions x^(n+1) (particle shifting, say),
        called once per step, the relaxation's included, before the forces there; it keeps the
        positions wrapped (sphlab.space.wrap). Nothing here."""

    def relax(self, st, steps: int) -> None:
        """Damped WCSPH at rest (KickDriftKick.relax_damped), on the summation density."""
        self._summing = True  # the relaxation runs on the summation density in either mode
        try:
            self.relax_damped(st, steps)
            self.summation_density(st, st.p.x, st.p.y)  # the continuity density starts from it
        finally:
            self._summing = False
