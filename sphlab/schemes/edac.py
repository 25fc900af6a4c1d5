"""Entropically damped artificial compressibility (EDAC) with the transport velocity:
Ramachandran & Puri, Computers & Fluids 179, 579-594, 2019 (their scheme for internal flows).

The momentum equation, the transport velocity with its background pressure p_b, the stress
A = rho v (v~ - v) and the kick-drift-kick step are sphlab/schemes/transport.py's. The pressure
is a state of its own, advanced by the EDAC equation (their Eq. 10, after Clausen 2013):

    dp/dt = -rho c^2 div v + nu_e lap p,        nu_e = alpha h c / 8    (their Eq. 18)

    dp_a/dt = rho_a c^2 sum_b (m_b / rho_b) v_ab . grad_a W_ab
              + nu_e / m_a sum_b (V_a^2 + V_b^2) eta_ab (p_a - p_b) r_ab . grad_a W_ab
                                                  / (|r_ab|^2 + 0.01 h^2),
    eta_ab = 2 rho_a rho_b / (rho_a + rho_b),   V = m / rho,   rho the summation density,

and the momentum equation's pressure is p_a - pavg_a, pavg_a the mean pressure over a's kernel
support (``average_pressure``; the paper's reduction of the background-pressure error, after
Basa, Quinlan & Lastiwka, IJNMF 60, 2009). alpha = 0.5 is the paper's recommendation: the
pressure's acoustic noise is damped without smearing the pressure field; sphlab's default is 2,
which damps a domain's slowest sound waves four times faster (a wave of wavenumber k loses its
energy at the rate nu_e k^2), and which the inviscid parabolic channel needs (below; measured:
docs/decisions.md, "EDAC's damping alpha").

Integration: p is updated in the drift, like a position, from the half-kicked velocities at
the midpoint positions x^n + dt/2 v~ (as wcsph's continuity density), which keeps the acoustic
part a leapfrog. Walls: a wall particle's pressure is extrapolated from the fluid's around
it (Adami, Hu & Adams, JCP 231, 2012, Eq. 27; below; wall_model.wall_density: summation) or
the fluid particle's (mirror); its velocity in the divergence is its wall's.

Initial pressure: the relaxation runs at rest from p = 0, so it ends with the lattice's own
equilibrium pressure; a scene's initial pressure field (Scene.initial_pressure: the Taylor-Green
vortex's exact one) is added at the first step of the flow, with the initial velocity, and not
before: at rest the field is unbalanced (nothing holds its gradient but the flow's inertia) and
would stir the lattice during the relaxation. Without one, the flow starts from the equilibrium.

Time-step bounds: transport.py's (CFL 0.25 h / (c + U), viscous 0.125 h^2 / nu, force bound)
and the pressure diffusion's 0.125 h^2 / nu_e = h / (alpha c) (the viscous bound with nu_e; at
the default alpha = 2 it is h / (2 c), twice the CFL bound, and binds only for alpha above
about 4).

Walls' pressure: Adami et al.'s Eq. 27 with the scene's body force g (its predictor terms)
and the acceleration a of the fluid sliding along a curved wall, p_w = Shepard average of
p_f + rho_f (g - a) . (r_w - r_f) (transport_loops.wall_pressure_pass): Shepard's zero
gradient on a flat wall, and on the annulus's walls too while the scene's centripetal
predictor term supplies the vortex's acceleration (g = a).

Where the wall flow's viscosity goes (issue 25; the paper's p_b = rho0 c^2, kept). A momentum
budget of the Rayleigh flow, plane by plane (the viscous term, the pressure, the advective
correction, particles crossing the planes), puts the flux estimator's shortfall against
operator_moment in the layer's bulk: the layer's rows, pushed by p_b, rearrange, the operator's
flux moment on them (the pass applied to u = y, through each plane) falls below its quadratic
moment, which operator_moment cannot see, and the particles' velocities correlate with that
arrangement. A smaller p_b closes the gap but lets the parabolic channel's mean density error
run away, so the default stays rho0 c^2 (measured: docs/decisions.md, "edac's background
pressure in wall-bounded shear").

Known limit (docs/results.md): the pressure answers div v, not the density, so nothing but the
background pressure holds the particle distribution (and its push is the SPH form of a
uniform pressure's gradient, zero in the continuum: it evens particle-scale disorder, not
density variations over many spacings); the summation density's error drifts
slowly where the flow is long and unforced (the annulus, the parabolic channel). The paper's
scenes ran unstable because of Adami et al.'s conservative stress term at slip walls, not of
the pressure (transport.py, "stress"); at the paper's alpha = 0.5 the parabolic channel ends
unstable, its fluid drifting towards one wall, which alpha >= 1 removes (docs/decisions.md,
"EDAC's damping alpha").

``divergence: transport`` puts v~ into the pressure equation's div instead: the summation
density changes at exactly sum_b m_b v~_ab . grad W (the particles move with v~), so the
pressure then tracks c^2 (rho - rho(0)) (tested) and restores the density the push moves. In
the uniform channel it keeps the particle counts and the density more even, at the cost of
profile noise where the paper's form keeps the plug flow exact; in the parabolic channel it is
worse, not better (measured: docs/decisions.md, issue 25's row). Not the default: an
experiment, and the test of the mechanism.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from .transport import TransportParams, TransportVelocityScheme
from .wcsph import VISCOUS

# eps / h^2 in the diffusion's 1 / (|r|^2 + eps): the usual 0.01 h^2 regulariser.
EPS = 0.01


class EDACParams(TransportParams):
    # advective: Adami's stress term made the paper's channels and annulus unstable at slip
    # walls (sphlab/schemes/transport.py, "stress"); Taylor-Green is unchanged by it.
    stress: Literal["advective", "conservative"] = Field(
        "advective", description="transport correction: (v~ - v).grad v, or Adami's div A")
    # 2, not the paper's recommended 0.5 (their Sec. 3.2): a sound wave of wavenumber
    # k loses its energy at nu_e k^2 (tested), and the inviscid parabolic channel, 38 spacings
    # wide, ran unstable at t = 615 of 2400 with 0.5 (its fluid drifting towards one wall),
    # ok with 1 and 2; at 2 Taylor-Green's decay is 0.983 of exact (0.989 at 0.5)
    # (docs/results.md, "Stability at the paper's durations"). 0 switches the damping off.
    alpha: float = Field(2.0, ge=0, le=20, description="EDAC damping alpha, nu_e = alpha h c / 8")
    # The paper subtracts each particle's neighbourhood mean pressure in the momentum equation
    # (true); false gives the plain symmetric form, which conserves momentum to round-off.
    average_pressure: bool = Field(True, description="subtract the neighbourhood mean pressure")
    # momentum: the paper's -rho c^2 div v; transport: -rho c^2 div v~, the rate at which the
    # summation density actually changes (the particles move with v~), so that the
    # background pressure's compression of the fluid is seen by the pressure (module
    # docstring: an experiment; the parabolic channel runs unstable with it).
    divergence: Literal["momentum", "transport"] = Field(
        "momentum", description="velocity in the pressure equation's div: v (paper) or v~")
    # scene: the scene's initial pressure field where it has one (Taylor-Green's exact field);
    # equilibrium: never, the flow starts from the relaxed lattice's own pressure (what a
    # scheme without a pressure state does), to measure what the initial field is worth.
    initial_pressure: Literal["scene", "equilibrium"] = Field(
        "scene", description="start from the scene's initial pressure field, or the equilibrium")


class EDAC(TransportVelocityScheme):
    name = "edac"
    description = ("entropically damped artificial compressibility (Ramachandran & Puri 2019) "
                   "with the transport velocity, KDK")
    Params = EDACParams

    def nu_edac(self, h: float, c: float) -> float:
        return self.params.alpha * h * c / 8.0

    def time_step_bounds(self, h, c, U, nu, h_mean) -> dict[str, tuple[float, str]]:
        out = super().time_step_bounds(h, c, U, nu, h_mean)
        nu_e = self.nu_edac(h_mean, c)
        if nu_e > 0:
            out["edac"] = (VISCOUS * h * h / nu_e,
                           f"{VISCOUS} h^2 / nu_e with h = {h:g}, nu_e = alpha h c / 8 = {nu_e:g}"
                           f" (scheme.alpha = {self.params.alpha:g})")
        return out

    def prepare(self, st) -> None:
        super().prepare(st)
        self.nu_e = self.nu_edac(self.h_mean, self.c)
        self.work["dp"] = np.zeros(st.nf)
        self.work["gx"] = np.zeros(st.nf)
        self.work["gy"] = np.zeros(st.nf)
        self.work["pr"][:] = 0.0  # the relaxation starts from a uniform pressure

    def describe(self, st) -> dict:
        scene = self._scene_pressure(st) is not None
        return {**super().describe(st), "edac_nu": self.nu_e,
                "initial_pressure": "scene" if scene else "equilibrium"}

    @property
    def pressure(self):
        """The fluid's pressure (a view of the state)."""
        return self.work["pr"]

    def _scene_pressure(self, st):
        if self.params.initial_pressure == "equilibrium":
            return None
        return st.scene.initial_pressure(st.p, st.nf, self.rho0)

    def _start(self, st) -> None:
        extra = self._scene_pressure(st)
        if extra is not None:
            self.work["pr"][: st.nf] += extra

    def _pressure(self, st, at_rest: bool) -> None:
        """The walls' pressure (extrapolated from the fluid's) and pavg; the fluid's is the state."""
        p, w, lp, nf = st.p, self.work, self.loops, st.nf
        own = st.wall_model.own_density
        if own:
            gx, gy = w["gx"], w["gy"]  # the scene's body force: its predictor terms over dt = 1
            gx[:], gy[:] = p.vx[:nf], p.vy[:nf]
            if not at_rest:
                st.scene.predictor(st, gx, gy, 1.0)
            gx -= p.vx[:nf]
            gy -= p.vy[:nf]
            lp.wall_pressure_pass(st.kern, st.nl.rows, p.x, p.y, st.period, p.rho,
                                  (p.vx, p.vy, gx, gy), (p.nx, p.ny, p.curv), w["pr"], nf,
                                  len(p), w["pr"])
        if self.params.average_pressure:
            lp.average_pressure_pass(st.kern, st.nl.rows, p.x, p.y, st.period, w["pr"], nf,
                                     own, w["pavg"])

    def _drift(self, st, dt: float) -> None:
        """p^(n+1) = p^n + dt dp/dt at the midpoint x^n + dt/2 v~, then x^(n+1) = x^n + dt v~."""
        p, w, nf = st.p, self.work, st.nf
        xs, ys = w["xs"], w["ys"]
        xs[:] = p.x + 0.5 * dt * w["tvx"]
        ys[:] = p.y + 0.5 * dt * w["tvy"]
        st.hold_walls(xs, ys)
        st.neighbors_at(xs, ys)
        h2 = self.h_mean * self.h_mean
        vx, vy = (w["tvx"], w["tvy"]) if self.params.divergence == "transport" else (p.vx, p.vy)
        self.loops.edac_pressure_pass(st.kern, st.nl.rows, xs, ys, st.period, st.props, p.rho,
                                      w["pr"], vx, vy, nf,
                                      (self.c * self.c, self.nu_e, EPS * h2),
                                      st.wall_model.own_density, st.wall_prm, w["dp"])
        w["pr"][:nf] += dt * w["dp"]
        super()._drift(st, dt)
