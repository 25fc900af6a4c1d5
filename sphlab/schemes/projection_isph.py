"""Projection incompressible SPH (ISPH): a pressure Poisson equation solved every step.

Cummins & Rudman, JCP 152, 584 (1999); Shao & Lo, Adv. Water Resour. 26, 787 (2003). The
standard incompressible SPH that density homogenisation (Fukunishi et al. 2019) is meant to
replace: where density homogenisation pushes the particles towards rho0 by a few explicit
corrector sweeps, the projection solves for the pressure that makes the velocity field
divergence-free. Each time step, at the positions x^n (or x^n + theta dt v^n, step 4):

1. Predictor: v* = v^n + dt a_visc(x^n, v^n) + (the scene's predictor terms), with a_visc the
   viscosity plugin's pair sum (the engine's viscosity pass; no-slip walls carry the wall
   model's ghost or wall velocities) and the summation density rho at x^n (Eq. 1).
2. Pressure Poisson equation, over every particle a, fluid and wall:

       div (grad p / rho)_a = (div v*)_a / dt + alpha (rho0 - rho_a) / (rho0 dt^2),

   with the Laplacian of Cummins & Rudman (1999, Eq. 23; Shao & Lo 2003, Eq. 13),

       div (grad p / rho)_a = sum_b m_b 8 / (rho_a + rho_b)^2 (p_a - p_b)
                              r_ab . grad_a W_ab / (|r_ab|^2 + eta^2),     eta = 0.1 h,

   and div v*_a = (1 / rho_a) sum_b m_b (v*_b - v*_a) . grad_a W_ab. Multiplied by -m_a each
   row is symmetric in (a, b): K p = -m rhs with K symmetric positive semi-definite, assembled
   as a scipy.sparse CSR matrix from numba-computed pair coefficients
   (sphlab/schemes/isph_loops.py) and solved by conjugate gradients with a Jacobi
   preconditioner, warm-started from the last step's pressure.
3. Correction: v^(n+1) = v* - dt (1 / rho) grad p with the difference gradient (the
   default, ``gradient: difference``) (1 / rho_a) grad p_a = (1 / rho_a) sum_b (m_b / rho_b)
   (p_b - p_a) grad_a W_ab, exact for a uniform pressure and so blind to its free constant,
   but not conservative (its pair terms carry 1 / rho_a); or with the symmetric,
   momentum-conserving (1 / rho_a) grad p_a = sum_b m_b (p_a / rho_a^2 + p_b / rho_b^2)
   grad_a W_ab (``symmetric``: the engine's pressure pass), whose uniform-pressure part is a
   force on every disordered particle. Fluid-wall terms go through the wall model's
   ``project``.
4. Move, ``position_update``: the operators of steps 1-3 (neighbours, density, divergence,
   Laplacian, gradient) are evaluated at x^n + theta dt v^n, then (the fluid; walls by their
   wall's velocity)

       euler:     theta = 0,   x^(n+1) = x^n + dt v^(n+1)               (first order)
       trapezoid: theta = 0,   x^(n+1) = x^n + dt (v^n + v^(n+1)) / 2   (Cummins & Rudman 1999)
       midpoint:  theta = 1/2, x^(n+1) = x^n + dt (v^n + v^(n+1)) / 2
       predictor: theta = 1,   x^(n+1) = x^n + dt (v^n + v^(n+1)) / 2   (Xu et al., JCP 228,
                                                                      6703, 2009; Lind 2012)

   The centred moves integrate the step's velocities by the trapezoid rule (second order in
   dt for given velocities); midpoint makes v^(n+1) divergence-free where the particles are
   half-way through the step. euler is density homogenisation's move (x(t + dt) = x(t) +
   v^(N) dt), kept for comparison.
5. Optionally particle shifting (Lind et al., JCP 231, 1499, 2012): dr_a = -D_a grad C_a with
   D_a = ``shift`` h |v_a| dt (Skillen et al., CMAME 265, 163, 2013), and the velocity carried
   to the shifted position by its Taylor expansion, v_a += (dr_a . grad) v_a. The concentration
   C_a = sum_b V_b W_ab counts the wall particles with their lattice volume m_b / rho0 (their
   own summation density is low in the outer wall rows, which would push the fluid off the
   wall), and the velocity gradient the no-slip walls' ghost velocities (slip walls: none).

The source. alpha = ``density_source`` weights the density-invariant source of Shao & Lo
(2003) added to the divergence-free one of Cummins & Rudman (1999); the default 0 is the
divergence-free projection. Density homogenisation already *is* a density-invariant
correction (explicit, iterated), so the divergence-free projection is the comparison that
differs from it in kind; the density-invariant source on its own is noisy (Lind et al. 2012
and Asai et al. 2012 report the pressure noise), and a small alpha (Asai et al.'s "stabilised"
ISPH, 0.01-0.1) is there to hold down the density drift that the divergence-free source cannot
see. The relaxation at rest before t = 0 uses the density-invariant source alone (weight
``relax_source``, 1: Shao & Lo's full step; velocities zeroed each step) with the difference
gradient: it moves the jittered lattice to a uniform density, as density homogenisation's
relaxation does (its pressures, large and negative where the jittered lattice is dilute, would
put the symmetric gradient in tension; measured: docs/decisions.md, "relaxation before t = 0").

Walls. The wall particles are unknowns of the PPE too, rows like the fluid's with their own
summation density and their own divergence (fluid v* and the walls' velocities), as in
Shao & Lo (2003), who solve the PPE on the wall particles: the walls are part of the one
incompressible continuum, moving with their wall, so that fluid approaching a wall compresses
the wall rows as well as its own and the pressure rises across the interface. Beyond the last
wall row there are no particles, and the SPH Laplacian's missing neighbours make that edge a
homogeneous Neumann boundary: with no free surface anywhere (every sphlab scene is enclosed or
periodic) the pressure is a pure Neumann problem. In the fluid-wall terms of the divergence
and of the correction the gradient goes through the wall model's ``project`` (normal-only walls
push along their normal only, and a flow sliding along them is not compressed by their
corrugation), and the correction takes the wall particle's own pressure (``wall_density:
summation``) or the fluid particle's (``mirror``: p_b := p_a, a mirrored, zero-normal-gradient
wall pressure), as the engine's pressure pass does for every scheme.

The null space. K's rows sum to zero, so the pressure is defined up to a constant, in periodic
boxes and walled channels alike (one constant per connected set of particles: a wall particle
out of every neighbour's reach, or wall rows out of the fluid's, is a set of its own). The
right-hand side is projected on K's range (its mean removed on each set), conjugate gradients
then converge on the consistent singular system, and the solution is shifted to a zero mean
over the fluid plus ``background`` rho0 U^2. The constant matters only through the symmetric
gradient on a disordered lattice, where a uniform pressure acts like WCSPH's background
pressure, in the momentum equation (not only in the transport, as TVF's): a negative one is
tensile (the Taylor-Green vortex's pressure falls to -0.5 rho0 U^2), a positive one pushes the
particles apart through their velocities, and the flow's energy goes into that particle-scale
motion. The difference gradient does not see it, and particle shifting (step 5) regularises
the positions instead, without touching the momentum beyond its Taylor correction.

Solver. Conjugate gradients (scipy.sparse.linalg.cg) because K is symmetric positive
semi-definite; Jacobi (the inverse diagonal) because K changes every step and Jacobi costs
nothing to build (an incomplete factorisation or an algebraic-multigrid hierarchy would be
rebuilt every step; pyamg would be a new dependency); warm-started from the last pressure,
which saves little here, since the pressure's particle-scale noise changes from step to step
(the iterations and the solve's share of the loop: docs/decisions.md, "the solver"). A solve
that does not reach ``tolerance`` (the relative residual |K p - b| / |b|) within
``max_iterations`` ends the run as 'unstable' with the residual in the reason, never as a crash.

Stability bounds (refused at validation as a UserError naming scheme.dt): a projection scheme
has no sound speed, so the CFL bound is the particle speed's, dt <= 0.25 h / U (Cummins &
Rudman 1999 use 0.25; Shao & Lo 0.1-0.25), and the explicit viscous term's dt <= 0.125 h^2 /
nu (Morris et al. 1997), with h the kernel's shortest axis scale and U the scene's reference
speed.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Literal

import numpy as np
import scipy.sparse as sp
from pydantic import Field
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import cg

from ..errors import Unstable
from ..space import wrap
from ..specialize import passes_for, plugin_functions
from . import SchemeParams
from .predictor_corrector import PredictorCorrector

LOOPS = Path(__file__).with_name("isph_loops.py")
# The literature constants of the time-step bounds (Cummins & Rudman 1999; Morris et al. 1997).
CFL = 0.25
VISCOUS = 0.125
# eta^2 / h^2 in the Laplacian's 1 / (|r|^2 + eta^2): eta = 0.1 h, the usual regulariser.
ETA2 = 0.01


def time_step_bounds(h: float, U: float, nu: float) -> dict[str, tuple[float, str]]:
    """The static bounds on dt, name -> (value, formula with its numbers)."""
    out = {"CFL": (CFL * h / U, f"{CFL} h / U with h = {h:g}, U = {U:g}")}
    if nu > 0:
        out["viscous"] = (VISCOUS * h * h / nu, f"{VISCOUS} h^2 / nu with h = {h:g}, nu = {nu:g}")
    return out


class ISPHParams(SchemeParams):
    # Time step (h/U). 0.1 is under both bounds of every shipped config (circular kernel at
    # h = 1.3: CFL 0.25 h / U = 0.325; viscous 0.125 h^2 / nu = 0.42 at Taylor-Green's
    # nu = 0.5) and of the elliptic kernel at f = 0.6 (CFL 0.25 beta / U = 0.158 at h = 1).
    dt: float = Field(0.1, gt=0, description="time step (h/U); refused above the bounds")
    # Relative residual |K p - b| / |b| the PPE solve must reach: the projection is
    # approximate anyway (its Laplacian is not the divergence of its gradient), and 1e-6
    # leaves the velocity's divergence far below that discretisation error.
    tolerance: float = Field(1e-6, gt=0, lt=1, description="PPE solver: relative residual")
    # Conjugate-gradient iterations allowed per solve; warm-started solves take tens.
    max_iterations: int = Field(1000, ge=1, description="PPE solver: iterations per solve")
    # alpha, the weight of Shao & Lo's density-invariant source (rho0 - rho) / (rho0 dt^2)
    # added to the divergence-free source; 0: the divergence-free projection of Cummins &
    # Rudman (see the module docstring).
    density_source: float = Field(0.0, ge=0, le=1,
                                  description="weight of the density-invariant PPE source")
    # Lind et al.'s particle shifting, D = shift h |v| dt (Skillen et al. 2013 take 2); 0: off.
    # On by default: without it the divergence-free projection, which never sees the density,
    # lets the particles cluster (the Rayleigh flow ran away at t = 7.8; docs/decisions.md).
    shift: float = Field(2.0, ge=0, le=10, description="particle shifting coefficient (0: off)")
    # The correction's pressure gradient. difference: sum_b (m_b / rho_b) (p_b - p_a) grad W
    # / rho_a, blind to the constant (the background below does nothing); symmetric: Cummins
    # & Rudman's momentum-conserving sum_b m_b (p_a / rho_a^2 + p_b / rho_b^2) grad W, which
    # a negative pressure turns tensile (the Taylor-Green vortex's -0.5 rho U^2 clumps its
    # particles) and a background pressure turns into particle-scale motion (module docstring).
    gradient: Literal["symmetric", "difference"] = Field(
        "difference", description="pressure gradient form of the correction")
    # The position update (module docstring, step 4). euler: operators at x^n, x^(n+1) = x^n +
    # dt v^(n+1) (first order); trapezoid: operators at x^n, x^(n+1) = x^n + dt (v^n +
    # v^(n+1)) / 2 (Cummins & Rudman 1999); midpoint: operators at x^n + dt v^n / 2, then the
    # trapezoid move; predictor: operators at x^n + dt v^n (Xu et al. 2009, Lind et al. 2012),
    # then the trapezoid move.
    position_update: Literal["euler", "trapezoid", "midpoint", "predictor"] = Field(
        "midpoint", description="position update: where the PPE is solved, how particles move")
    # The pressure's free constant: 0 mean over the fluid plus this many rho0 U^2 (seen by
    # the symmetric gradient only).
    background: float = Field(0.0, ge=0, le=10, description="pressure offset / (rho0 U^2)")
    # The weight of the density-invariant source in the relaxation: 1 is Shao & Lo's full
    # step. The relaxation always corrects with the difference gradient: with the symmetric
    # one the pressures of -3 rho0 U^2 and below that a 3 % density error makes at dt = 0.1
    # clump the particles (the annulus ran away within 3 steps, at every weight down to 0.2).
    relax_source: float = Field(1.0, gt=0, le=1, description="density source weight at rest")


class ProjectionISPH(PredictorCorrector):
    name = "projection_isph"
    description = ("projection ISPH: pressure Poisson equation per step (Cummins & Rudman 1999,"
                   " Shao & Lo 2003), Jacobi-preconditioned CG")
    Params = ISPHParams
    incompatible = {}

    def time_step_bounds_for(self, scene, kernel, viscosity) -> dict[str, tuple[float, str]]:
        """CFL and viscous bounds with h the kernel's shortest axis scale."""
        return time_step_bounds(min(kernel.axes()), scene.reference_speed(), viscosity.nu)

    def prepare(self, st) -> None:
        k = st.kernel
        self.refuse_time_step(st)
        self.rho0 = self.reference_density(st)
        self.h_min = min(k.axes())
        self.h_mean = math.sqrt(k.axes()[0] * k.axes()[1])
        self.loops = passes_for(LOOPS, **plugin_functions(k, st.wall_model, st.viscosity))
        nf, n = st.nf, len(st.p)
        self.work = {key: np.zeros(n) for key in ("ux", "uy", "div", "pt", "p", "x0", "y0")}
        self.work.update({key: np.zeros(nf) for key in ("ax", "ay", "vx", "vy")})
        self.work["indptr"] = np.zeros(n + 1, np.int64)
        self.work["cgrad"], self.work["vgrad"] = np.zeros((nf, 2)), np.zeros((nf, 4))
        self.reset_stats()

    def reset_stats(self) -> None:
        """Forget the PPE statistics (relax() calls it, so that they describe the time loop)."""
        self.stats = {"solves": 0, "iterations": 0, "max_iterations": 0, "assembly_s": 0.0,
                      "solve_s": 0.0, "max_residual": 0.0, "max_shift": 0.0}

    def summary(self, st) -> dict:
        """The PPE's cost over the time loop: iterations per solve, assembly and solve time."""
        s = self.stats
        n = max(s["solves"], 1)
        return {"ppe_iterations_mean": s["iterations"] / n,
                "ppe_iterations_max": s["max_iterations"],
                "ppe_assembly_time_s": s["assembly_s"], "ppe_solve_time_s": s["solve_s"],
                "ppe_residual_max": s["max_residual"], "shift_max": s["max_shift"]}

    def matrix(self, st):
        """K (CSR, every particle) at the current positions, densities and neighbour table."""
        p, n, w = st.p, len(st.p), self.work
        nnz = int(self.loops.row_pointers(st.nl.rows.counts, n, w["indptr"]))
        indices, data = np.empty(nnz, np.int32), np.empty(nnz)
        h = self.h_mean
        self.loops.ppe_matrix(st.kern, st.nl.rows, p.x, p.y, st.period, p.m, p.rho, n,
                              ETA2 * h * h, w["indptr"], indices, data)
        return sp.csr_matrix((data, indices, w["indptr"].copy()), shape=(n, n))

    @staticmethod
    def consistent(K, b) -> np.ndarray:
        """b projected on K's range: its mean removed on each connected set of particles
        (the constant on each is in K's null space; a wall particle with no neighbour at all,
        or a block of wall rows out of the fluid's reach, is a set of its own)."""
        K.eliminate_zeros()  # pairs beyond an elliptic support couple nothing
        ncomp, labels = connected_components(K, directed=False)
        if ncomp == 1:
            return b - b.mean()
        mean = np.bincount(labels, b, ncomp) / np.bincount(labels, None, ncomp)
        return b - mean[labels]

    def solve(self, K, b, step) -> np.ndarray:
        """p with K p = b (b projected on K's range), warm-started from the last pressure."""
        prm, w = self.params, self.work
        b = self.consistent(K, b)
        diag = K.diagonal()
        inv = np.where(diag > 0.0, 1.0 / np.where(diag > 0.0, diag, 1.0), 1.0)
        count = [0]

        def counter(_):
            count[0] += 1

        p, info = cg(K, b, x0=w["p"], rtol=prm.tolerance, atol=0.0, maxiter=prm.max_iterations,
                     M=sp.diags(inv), callback=counter)
        bn = float(np.linalg.norm(b))
        res = float(np.linalg.norm(K @ p - b)) / bn if bn > 0 else 0.0
        if info != 0 or not np.isfinite(res):
            raise Unstable(f"the PPE solver (Jacobi-preconditioned CG) did not converge at step "
                           f"{step}: relative residual {res:.3g} after {count[0]} iterations "
                           f"(scheme.tolerance = {prm.tolerance:g}, scheme.max_iterations = "
                           f"{prm.max_iterations})")
        s = self.stats
        s["solves"] += 1
        s["iterations"] += count[0]
        s["max_iterations"] = max(s["max_iterations"], count[0])
        s["max_residual"] = max(s["max_residual"], res)
        return p

    def pressure(self, st, ux, uy, alpha) -> np.ndarray:
        """The PPE's pressure for the velocity field (ux, uy) of every particle, into work p."""
        p, nf, dt, w = st.p, st.nf, self.params.dt, self.work
        t0 = time.perf_counter()
        self.loops.divergence(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, ux, uy, p.rho,
                              nf, len(p), st.wall_prm, w["div"])
        rhs = w["div"] / dt
        if alpha > 0.0:
            rhs[:nf] += alpha * (self.rho0 - p.rho[:nf]) / (self.rho0 * dt * dt)
        K = self.matrix(st)
        t1 = time.perf_counter()
        sol = self.solve(K, -p.m * rhs, st.step)
        sol -= sol.mean() if nf == 0 else sol[:nf].mean()
        sol += self.params.background * self.rho0 * st.scene.reference_speed() ** 2
        w["p"][:] = sol
        self.stats["assembly_s"] += t1 - t0
        self.stats["solve_s"] += time.perf_counter() - t1
        return w["p"]

    def project(self, st, vx, vy, alpha, gradient=None) -> None:
        """v = v* - dt (1 / rho) grad p, fluid velocities (vx, vy) in place."""
        p, nf, w, dt = st.p, st.nf, self.work, self.params.dt
        ux, uy = w["ux"], w["uy"]
        ux[:nf], uy[:nf] = vx, vy
        ux[nf:], uy[nf:] = p.vx[nf:], p.vy[nf:]
        pr = self.pressure(st, ux, uy, alpha)
        if (gradient or self.params.gradient) == "difference":
            self.loops.difference_gradient(st.kern, st.nl.rows, p.x, p.y, st.period, st.props,
                                           pr, p.rho, nf, st.wall_prm, w["ax"], w["ay"])
        else:
            pt = w["pt"]
            np.divide(pr, p.rho * p.rho, out=pt)
            st.engine.pressure_force(p.x, p.y, pt, 1.0, w["ax"], w["ay"])
        vx += dt * w["ax"]
        vy += dt * w["ay"]

    def shift_particles(self, st) -> None:
        """Lind et al.'s shifting at x^(n+1), with the densities of x^n (the step's volumes)."""
        p, nf, w = st.p, st.nf, self.work
        st.neighbors_at(p.x, p.y)
        gvx, gvy = st.wall_model.viscous_velocities(st)
        self.loops.shifting_terms(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, gvx, gvy,
                                  p.rho, self.rho0, nf, st.wall_prm, w["cgrad"], w["vgrad"])
        big = self.loops.apply_shift(p.x, p.y, p.vx, p.vy, w["cgrad"], w["vgrad"],
                                     self.params.shift, self.h_mean, self.params.dt, nf)
        self.stats["max_shift"] = max(self.stats["max_shift"], float(big))

    def _theta(self, at_rest: bool) -> tuple[str, float]:
        """The position update (euler at rest) and where its operators sit, x^n + theta dt v^n."""
        mode = "euler" if at_rest else self.params.position_update
        return mode, {"euler": 0.0, "trapezoid": 0.0, "midpoint": 0.5, "predictor": 1.0}[mode]

    def begin_step(self, st, at_rest: bool) -> None:
        """The rows and densities at x^n + theta dt v^n (walls with their velocity)."""
        p, w, dt = st.p, self.work, self.params.dt
        _, theta = self._theta(at_rest)
        if theta > 0.0:
            w["x0"][:], w["y0"][:] = p.x, p.y
            p.x += theta * dt * p.vx
            p.y += theta * dt * p.vy
            st.hold_walls(p.x, p.y)
            wrap(p.x, p.y, st.origin, st.period)
        self.begin_forces(st)
        self.density(st, p.x, p.y)

    def correct_velocities(self, st, vx, vy, at_rest: bool) -> None:
        """The projection; at rest on the density-invariant source alone."""
        if at_rest:
            self.project(st, vx, vy, self.params.relax_source, "difference")
        else:
            self.project(st, vx, vy, self.params.density_source)

    def move(self, st, vx, vy, at_rest: bool) -> None:
        """Back to x^n, then the position update; shifting at x^(n+1) after the flow's steps."""
        prm, p, nf, w, dt = self.params, st.p, st.nf, self.work, self.params.dt
        mode, theta = self._theta(at_rest)
        if theta > 0.0:
            p.x[:], p.y[:] = w["x0"], w["y0"]
        if mode == "euler":
            p.x[:nf] += dt * vx
            p.y[:nf] += dt * vy
        else:  # the trapezoid: the mean of the step's two velocities
            p.x[:nf] += 0.5 * dt * (p.vx[:nf] + vx)
            p.y[:nf] += 0.5 * dt * (p.vy[:nf] + vy)
        p.x[nf:] += dt * p.vx[nf:]  # wall particles move with their wall's velocity
        p.y[nf:] += dt * p.vy[nf:]
        st.hold_walls(p.x, p.y)
        p.vx[:nf] = vx
        p.vy[:nf] = vy
        if prm.shift > 0.0 and not at_rest:
            self.shift_particles(st)
        wrap(p.x, p.y, st.origin, st.period)

    def relax(self, st, steps: int) -> None:
        """Density-invariant projections at rest (PredictorCorrector.relax); the PPE
        statistics restart for the time loop."""
        super().relax(st, steps)
        self.work["p"][:] = 0.0  # the relaxation's pressure is no guess for the flow's
        self.reset_stats()
