"""The transport-velocity formulation that the ``tvf`` and ``edac`` schemes share.

Adami, Hu & Adams, "A transport-velocity formulation for smoothed particle hydrodynamics",
JCP 241, 292-307, 2013 (TVF); Ramachandran & Puri, "Entropically damped artificial
compressibility for SPH", Computers & Fluids 179, 579-594, 2019 (EDAC). Particles carry a
momentum velocity v and move with a transport velocity v~, which differs from v by the push of
a uniform background pressure p_b; the momentum equation gains the stress A = rho v (v~ - v)
that this difference carries (d~/dt is the derivative along v~):

    density     rho_a = sum_b m_b W_ab                                      (summation)
    momentum    d~v_a/dt = 1/m_a sum_b (V_a^2 + V_b^2) [-p~_ab grad_a W_ab
                                                        + (A_a + A_b)/2 . grad_a W_ab]
                           + (viscous acceleration of the viscosity plugin) + (scene terms)
                (Adami et al.'s form; the stress term sphlab uses by default is below)
                p~_ab = (rho_b p_a + rho_a p_b) / (rho_a + rho_b),   V = m / rho
    transport   v~_a = v_a + dt/2 b_a,  b_a = -(p_b / m_a) sum_b (V_a^2 + V_b^2) grad_a W_ab
    position    d r_a/dt = v~_a

The stress term ("stress", ``scheme.stress``). The particles carry v but move with v~, so
along their paths d~v/dt = dv/dt + (v~ . grad) v = Dv/Dt + ((v~ - v) . grad) v: the exact
kinematics add the advection of v by v~ - v to the momentum equation. Adami et al.'s
(1/rho) div A = ((v~ - v) . grad) v + v div(rho (v~ - v)) / rho carries a second part, which
depends on v itself, not on its differences, and so on the frame (a uniform flow U gains
U div(rho (v~ - v)) / rho wherever the background pressure moves particles). ``advective``
(edac's default) keeps the Galilean-invariant first part only, in the difference form

    a_a += sum_b V_b (v_b - v_a) ((v~_a - v_a) . grad_a W_ab)      (fluid neighbours),

zero for a uniform v on any particle arrangement; ``conservative`` (tvf's default) is Adami's
pair form above (antisymmetric: linear momentum conserved to round-off, which the advective
form is not).
Why (measured: docs/decisions.md, "the transport correction in the momentum equation";
docs/results.md): next to a slip wall the background pressure's normal push on the first fluid
layer does not average out, and Adami's second part turns it into a shear stress
rho U (v~ - v)_n that brakes the first layer: the stress term feeds the disturbance energy next
to the walls, and the paper's channels and annulus went unstable (edac; tvf's uniform channel);
with the advective form a uniform flow between slip walls stays exactly uniform, and the
Taylor-Green vortex decays as before. Its own near-wall defect: the same persistent (v~ - v)_n
times the shear du/dn of a sheared flow at the wall (the one-sided gradient) is a drag on the
parabolic channel's mean velocity, tvf's larger than edac's (so tvf keeps Adami's form; edac's
channel also needs its damping alpha: sphlab/schemes/edac.py).

The pressure p is each scheme's: tvf's equation of state of the summation density, edac's own
evolution equation (sphlab/schemes/tvf.py, sphlab/schemes/edac.py). b vanishes on a uniform
lattice and pushes particles from crowded to sparse places, which keeps the distribution
uniform without changing the momentum. The pair loops are sphlab/schemes/transport_loops.py,
bound to the run's kernel, wall model and viscosity like the engine's (sphlab.specialize); the
viscous term is the engine's viscosity_pass, so walls, kernels and viscosity operators enter
exactly as in wcsph: a wall particle has its own summation density (and pressure) or mirrors the
fluid particle's (wall_model.wall_density), a no-slip wall's particles carry the wall model's
viscous velocities, every fluid-wall gradient passes through the wall model's ``project``; wall
particles have v~ = v and no stress A.

Time integration, kick-drift-kick (velocity Verlet, as Adami et al. 2013), one force
evaluation per step:

    v^(n+1/2)  = v^n + dt/2 a^n
    v~^(n+1/2) = v^(n+1/2) + dt/2 b^n
    x^(n+1)    = x^n + dt v~^(n+1/2)       (edac: p updated here, at the midpoint)
    v^(n+1)    = v^(n+1/2) + dt/2 a(x^(n+1), v^(n+1/2), v~^(n+1/2))

Time-step bounds (Adami et al. 2013; Monaghan 1992), h the smallest kernel axis scale:
dt <= 0.25 h / (c + U) (CFL), dt <= 0.125 h^2 / nu (viscous); a config above either (or above a
scheme's own) is refused with a UserError naming scheme.dt. The force bound
0.25 sqrt(h / |a|max) is checked at every force evaluation and ends a run as 'unstable'.

Relaxation before t = 0: the scheme at rest (walls still, no viscosity, fluid velocities damped
by relax_damping after each step), background pressure on, so the jittered lattice settles into
this scheme's own equilibrium.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from ..space import wrap
from ..specialize import passes_for, plugin_functions
from . import SchemeParams
from .kdk import KickDriftKick
from .wcsph import time_step_bounds as wcsph_bounds

TEMPLATE = Path(__file__).resolve().with_name("transport_loops.py")


def transport_loops(st):
    """The loops of transport_loops.py with the run's kernel, wall model and viscosity bound."""
    return passes_for(TEMPLATE, **plugin_functions(st.kernel, st.wall_model, st.viscosity))


class TransportParams(SchemeParams):
    # Time step (h/U): 0.02 is under the CFL bound 0.25 / 11 = 0.0227 at mach 0.1 (U = 1,
    # h = 1); a dt above a bound is refused, not clipped.
    dt: float = Field(0.02, gt=0, description="time step (h/U); refused above the bound")
    # U / c = 0.1: density varies ~1 %, the papers' c = 10 U.
    mach: float = Field(0.1, gt=0, le=0.5, description="U / c, sets the speed of sound")
    # p_b in units of rho0 c^2: 1 is both papers' choice for internal flows (p_b = p0 = rho0
    # c^2) and PySPH's Taylor-Green example's.
    background: float = Field(1.0, ge=0, le=10,
                              description="background pressure p_b / (rho0 c^2) of v~")
    # Damped steps at rest before t = 0, as wcsph's (two acoustic crossings of the paper's
    # channel at dt = 0.02, mach 0.1).
    relax_steps: int = Field(400, ge=0, description="damped relaxation steps before t = 0")
    relax_damping: float = Field(0.05, gt=0, le=1, description="velocity damping per relax step")
    # The transport correction of the momentum equation (module docstring, "stress"); each
    # scheme sets its default (edac: advective, tvf: conservative; docs/decisions.md).
    stress: Literal["advective", "conservative"] = Field(
        "conservative", description="transport correction: (v~ - v).grad v, or Adami's div A")


class TransportVelocityScheme(KickDriftKick):
    """The shared step; a subclass gives the pressure (``_pressure``) and may add bounds."""

    Params = TransportParams
    incompatible = {}

    def time_step_bounds(self, h, c, U, nu, h_mean) -> dict[str, tuple[float, str]]:
        """The static bounds on dt, name -> (value, formula with its numbers): wcsph's CFL and
        viscous ones; ``h`` is the kernel's shortest axis scale, ``h_mean`` its geometric mean
        (for a scheme's own terms)."""
        return wcsph_bounds(h, c, U, nu)

    def time_step_bounds_for(self, scene, kernel, viscosity) -> dict[str, tuple[float, str]]:
        U = scene.reference_speed()
        a, b = kernel.axes()
        c = scene.sound_speed_scale(viscosity.nu) / self.params.mach
        return self.time_step_bounds(min(a, b), c, U, viscosity.nu,
                                     h_mean=math.sqrt(a * b))

    def prepare(self, st) -> None:
        super().prepare(st)
        self.pb = self.params.background * self.rho0 * self.c * self.c
        self.loops = transport_loops(st)
        nf, n = st.nf, len(st.p)
        self.work = {key: np.zeros(n) for key in ("pr", "pavg", "tvx", "tvy", "xs", "ys")}
        self.work.update({key: np.zeros(nf) for key in ("ax", "ay", "bx", "by", "vax", "vay")})
        self._started = False  # whether the first step of the flow (not the relaxation) ran
        self.summation_density(st, st.p.x, st.p.y)

    def describe(self, st) -> dict:
        return {"background_pressure": self.pb, "sound_speed": self.c}

    def _pressure(self, st, at_rest: bool) -> None:
        """Fill work pr (fluid, and walls when their own density counts) and pavg; ``at_rest``:
        the relaxation (no scene terms)."""
        raise NotImplementedError

    def forces(self, st, at_rest: bool) -> None:
        """a and b at the current state into work ax, ay, bx, by (summation density first)."""
        p, w, nf, lp = st.p, self.work, st.nf, self.loops
        self.begin_forces(st)
        self.summation_density(st, p.x, p.y)
        self._pressure(st, at_rest)
        own, rows = st.wall_model.own_density, st.nl.rows
        vel = (p.vx, p.vy, w["tvx"], w["tvy"])
        stress = (self.params.stress == "conservative", self.pb)
        lp.momentum_pass(st.kern, rows, p.x, p.y, st.period, st.props, p.rho, w["pr"],
                         w["pavg"], vel, nf, own, st.wall_prm, stress, w["ax"], w["ay"],
                         w["bx"], w["by"])
        if st.viscosity.active and not at_rest:
            vx, vy = st.wall_model.viscous_velocities(st)
            st.engine.viscous_acceleration(vx, vy, w["vax"], w["vay"])
            w["ax"] += w["vax"]
            w["ay"] += w["vay"]
        self.check_force_bound(st)
        self.fresh = True

    def _transport_velocity(self, st, half: float) -> None:
        """v~ = v + dt/2 b for the fluid; wall particles move with their wall (v~ = v)."""
        p, nf, w = st.p, st.nf, self.work
        w["tvx"][:] = p.vx
        w["tvy"][:] = p.vy
        w["tvx"][:nf] += half * w["bx"]
        w["tvy"][:nf] += half * w["by"]

    def _drift(self, st, dt: float) -> None:
        """x^(n+1) = x^n + dt v~ (a scheme with a pressure state updates it here too)."""
        p, w = st.p, self.work
        p.x += dt * w["tvx"]
        p.y += dt * w["tvy"]
        st.hold_walls(p.x, p.y)
        wrap(p.x, p.y, st.origin, st.period)

    def _start(self, st) -> None:
        """Called once, before the first step of the flow (after the relaxation)."""

    def begin_step(self, st, at_rest: bool) -> None:
        """The flow's first step (after the relaxation) starts the scheme's own state."""
        if not at_rest and not self._started:
            self._started = True
            self._start(st)
            self.fresh = False
            # v~ = v until the first transport velocity: the relaxation's v~ (~0) against the
            # flow's v would make the first stress -rho v v, which depends on the frame
            self.work["tvx"][:] = st.p.vx
            self.work["tvy"][:] = st.p.vy

    def drift(self, st, dt: float, at_rest: bool) -> None:
        """v~ from the half-kicked v, then the particles (and a pressure state) move on v~."""
        self._transport_velocity(st, 0.5 * dt)
        self._drift(st, dt)

    def relax(self, st, steps: int) -> None:
        """Damped steps at rest (KickDriftKick.relax_damped); the flow's first step follows."""
        try:
            self.relax_damped(st, steps)
        finally:
            self._started = False
