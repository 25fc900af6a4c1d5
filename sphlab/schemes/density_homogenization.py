"""The paper's incompressible scheme: density homogenisation by a predictor-corrector loop.

Fukunishi et al. 2019, Sec. 2.1 and Fig. 1. Each time step:

1. Predictor (Eq. 3): v^(0) = v(t) + dt a_explicit, with v(t) the last step's displacement over
   dt, the viscous acceleration of the viscosity operator and the scene's predictor terms.
2. Repeat N times: tentative move x* = x(t) + v^(n) dt; summation density rho* at x* (Eq. 1);
   velocity correction (Eq. 4) dv = -C sum_b m_b [p_a + p_b] grad_a W_ab with
   p = (rho* - rho0) / rho*^2; v^(n+1) = v^(n) + dv (Eq. 5).
3. Final move x(t + dt) = x(t) + v^(N) dt.

C (``correction``) and N (``iterations``) are not given in the paper; they decide accuracy and
stability and so are parameters of every study. C may instead be set relative to the kernel on
the scene's lattice (:mod:`sphlab.schemes.corrector_stability`): as a fraction of the linear
stability bound (``bound_fraction``), or by the effective Mach number of long waves in the
kernel's weakest direction (``mach``), so that kernels and resolutions compare at equal
stiffness. Every run reports the C it used, its fraction of the bound and its Mach number.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..errors import UserError
from ..space import wrap
from . import SchemeParams
from .predictor_corrector import PredictorCorrector
from .corrector_stability import (correction_bound, correction_for_mach, corrector_mach,
                                  lattice_response)
from .wcsph import VISCOUS


class DHParams(SchemeParams):
    # Time step in units of h / U. The paper: 0.05 (channels), 0.25 (Rayleigh flow, annulus).
    dt: float = Field(0.05, gt=0, description="time step (h/U)")
    # N, corrector iterations per step.
    iterations: int = Field(4, ge=1, le=200, description="corrector iterations N per step")
    # C, strength of the velocity correction (Eq. 4), in h^4 / (m t) units: C dt is the push.
    # At most one of correction, bound_fraction and mach is given; none of them: C = 1.
    correction: float | None = Field(None, gt=0, description="corrector strength C (Eq. 4)")
    # Or C as this fraction of the linear stability bound for N iterations on the scene's
    # lattice (sphlab/schemes/corrector_stability.py; 1 is the bound itself).
    bound_fraction: float | None = Field(
        None, gt=0, lt=2, description="C as a fraction of the linear stability bound")
    # Or C such that long waves across the kernel's weakest direction travel at U / mach (the
    # corrector's effective sound speed; U the scene's reference speed).
    mach: float | None = Field(None, gt=0, le=10, description="C from an effective Mach number")
    # rho0 is lowered by this fraction: a small background pressure that keeps strong
    # corrections quiet (docs/method.md, "Pitfalls").
    background: float = Field(0.0, ge=0, lt=0.5, description="fraction by which rho0 is lowered")
    # Neighbour-list skin 0.1, not the base's 0.3: fewer pairs a row for the N corrector
    # passes of every step, at the cost of more frequent rebuilds
    skin: float = Field(0.1, ge=0, description="neighbour-list skin (a length, scene units)")
    # Cancel the net torque of the corrector's fluid-fluid forces, which are not central with
    # an elliptic kernel (docs/method.md, "A torque-free corrector"): by a rigid counter-
    # rotation of the fluid about its centre of mass (global; a domain without periodic axes,
    # where angular momentum is defined), or by couples within each particle's kernel
    # neighbourhood (neighbourhood). null: global for anisotropic kernels where it is defined,
    # else none (circular kernels' forces are central already).
    torque_free: Literal["none", "global", "neighbourhood"] | None = Field(
        None, description="cancel the corrector's torque: none, global (rigid counter-rotation) "
                          "or neighbourhood (couples); null: global for anisotropic kernels "
                          "in domains without periodic axes")

    @model_validator(mode="after")
    def _one_strength(self):
        given = [k for k in ("correction", "bound_fraction", "mach") if getattr(self, k) is not None]
        if len(given) > 1:
            raise ValueError(f"give one of correction, bound_fraction and mach, not "
                             f"{' and '.join(given)} (set the others to null)")
        return self


class DensityHomogenization(PredictorCorrector):
    name = "density_homogenization"
    description = "the paper's incompressible SPH: predictor + N density-homogenising corrections"
    Params = DHParams

    def check(self, plugins: dict) -> list[str]:
        """``mach`` needs a kernel that couples the particle layers in every direction."""
        if self.params.mach is None or "scene" not in plugins or "kernel" not in plugins:
            return []
        c = self.corrector_strength(plugins["scene"], plugins["kernel"])
        if np.isfinite(c):
            return []
        return [f"scheme.mach: kernel {plugins['kernel'].name!r} does not couple the particle "
                f"layers across its minor axis on this lattice (long-wave response 0), so no "
                f"corrector strength gives mach {self.params.mach:g}; give scheme.correction "
                f"or scheme.bound_fraction"]

    def corrector_strength(self, scene, kernel, resp=None) -> float:
        """C: ``correction`` as given, or derived from ``bound_fraction`` or ``mach`` on the
        scene's lattice with this kernel (sphlab/schemes/corrector_stability.py; ``resp``: the
        lattice's response, if already computed)."""
        prm = self.params
        if prm.bound_fraction is None and prm.mach is None:
            return 1.0 if prm.correction is None else prm.correction
        resp = resp or lattice_response(kernel, *scene.lattice_spacing())
        if prm.bound_fraction is not None:
            return prm.bound_fraction * correction_bound(resp, prm.iterations, prm.dt)
        return correction_for_mach(resp, prm.iterations, prm.dt, prm.mach,
                                   scene.reference_speed())

    def describe(self, st) -> dict:
        """The corrector's strength as C, as a fraction of its linear stability bound on the
        scene's lattice, and as the effective Mach number of long waves (weakest direction)."""
        prm, resp = self.params, self._response
        nu, h = st.viscosity.nu, min(st.kernel.axes())
        # the explicit predictor's viscous bound (the explicit schemes refuse a dt above it);
        # reported, not enforced: the paper's f sweep runs past it, and where it does is a result
        over = prm.dt / (VISCOUS * h * h / nu) if nu > 0 else 0.0
        return {"viscous_dt_fraction": over,
                "corrector_C": self.strength,
                "corrector_bound_fraction": self.strength / correction_bound(resp, prm.iterations,
                                                                             prm.dt),
                "corrector_mach": corrector_mach(resp, prm.iterations, prm.dt, self.strength,
                                                 st.scene.reference_speed())}

    def prepare(self, st) -> None:
        self.rho0 = self.reference_density(st) * (1.0 - self.params.background)
        self._response = lattice_response(st.kernel, *st.scene.lattice_spacing())
        self.strength = self.corrector_strength(st.scene, st.kernel, self._response)
        if not np.isfinite(self.strength):
            raise UserError(self.check({"scene": st.scene, "kernel": st.kernel}))
        nf, n = st.nf, len(st.p)
        self.work = {k: np.zeros(n) for k in ("xs", "ys", "pt")}
        self.work.update({k: np.zeros(nf) for k in ("vx", "vy", "dvx", "dvy", "ax", "ay",
                                                      "tau", "lever")})
        self.torque_mode = self._torque_mode(st)
        self.torque_free = self.torque_mode != "none"

    def correct(self, st, x, y, c, out_x, out_y) -> None:
        """Eq. 4: dv = -C sum_b m_b (p_a + p_b) grad_a W_ab, p = (rho* - rho0) / rho*^2."""
        p, pt = st.p, self.work["pt"]
        n = len(p) if st.wall_model.own_density else st.nf
        st.passes.homogenisation_pressure(p.rho, self.rho0, pt, n)
        st.engine.pressure_force(x, y, pt, c, out_x, out_y)

    def begin_step(self, st, at_rest: bool) -> None:
        """The rows at x(t), and the densities at x(t) that the viscous term reads."""
        self.begin_forces(st)
        if st.viscosity.active and not at_rest:
            self.density(st, st.p.x, st.p.y)

    def iterate(self, st, n_iter, vx, vy, xs, ys) -> None:
        """N corrector iterations in compiled code, returning to Python only to rebuild the list."""
        done = 0
        while done < n_iter:
            done += self.corrector_call(st, n_iter - done, vx, vy, xs, ys, st.nl.rebuild_shift)
            if done < n_iter:
                st.neighbors_at(xs, ys)

    def corrector_call(self, st, n_iter, vx, vy, xs, ys, max_shift) -> int:
        """One compiled call of up to ``n_iter`` iterations; it stops early (returning the
        number done) once a tentative position is ``max_shift`` from the list's positions."""
        p, w, nl = st.p, self.work, st.nl
        ctl = (n_iter, self.params.dt, self.strength, self.rho0, st.nf, st.wall_model.own_density,
               self.torque_free)
        return st.passes.corrector_iterations(
            st.kernel.shape(0.0), st.kern, nl.rows, (nl.ref_x, nl.ref_y, max_shift), p.x, p.y,
            st.period, st.props, ctl, st.wall_prm, vx, vy, xs, ys, p.rho, w["pt"],
            w["dvx"], w["dvy"], self._pair_gradients(st), w["tau"])

    def _torque_mode(self, st) -> str:
        mode = self.params.torque_free
        if mode is not None:
            return mode
        return "global" if st.kernel.anisotropic and not np.any(st.period > 0) else "none"

    def cancel_torque(self, st, vx, vy, xs, ys) -> None:
        """Counter the torque the step's corrections added (the shares accumulated in the
        work array ``tau``): a rigid rotation of the fluid about its centre of mass (global),
        or tangential pair forces at the tentative positions (passes.couple_pass)."""
        p, w = st.p, self.work
        if self.torque_mode == "global":
            nf = st.nf
            m, x, y = p.m[:nf], p.x[:nf], p.y[:nf]
            dx, dy = x - np.dot(m, x) / m.sum(), y - np.dot(m, y) / m.sum()
            spin = w["tau"].sum() / np.dot(m, dx * dx + dy * dy)
            vx += spin * dy
            vy -= spin * dx
            return
        st.passes.couple_weights(st.kern, st.nl.rows, p.x, p.y, xs, ys, st.period, st.nf,
                                 w["lever"])
        st.passes.couple_pass(st.kern, st.nl.rows, xs, ys, st.period, p.m, st.nf, w["tau"],
                              w["lever"], vx, vy)

    def _pair_gradients(self, st) -> tuple:
        """(pgx, pgy) for the corrector's stored pair gradients, one column per entry of the
        longest row (grown as the rows grow); a 1 x 1 placeholder when one kernel serves a
        pair (st.kern a OneKern), where they are not used."""
        w = self.work
        stored = not st.iso or self.torque_free
        cols = int(st.nl.rows.counts.max(initial=1)) if stored else 1
        rows = len(st.p) if stored else 1
        have = w.get("pgx")
        if have is None or have.shape[0] != rows or have.shape[1] < cols:
            w["pgx"], w["pgy"] = np.empty((rows, cols)), np.empty((rows, cols))
        return (w["pgx"], w["pgy"])

    def correct_velocities(self, st, vx, vy, at_rest: bool) -> None:
        """Step 2: N density-homogenising corrections (and the torque's cancellation)."""
        p, nf, w, dt = st.p, st.nf, self.work, self.params.dt
        xs, ys = w["xs"], w["ys"]
        # Wall particles go straight to their place at t + dt; fluid moves tentatively.
        xs[nf:] = p.x[nf:] + dt * p.vx[nf:]
        ys[nf:] = p.y[nf:] + dt * p.vy[nf:]
        st.hold_walls(xs, ys)
        w["tau"][:] = 0.0
        self.iterate(st, self.params.iterations, vx, vy, xs, ys)
        if self.torque_free:
            self.cancel_torque(st, vx, vy, xs, ys)

    def move(self, st, vx, vy, at_rest: bool) -> None:
        """Step 3: x(t + dt) = x(t) + v^(N) dt; the walls where the corrector put them."""
        p, nf, w, dt = st.p, st.nf, self.work, self.params.dt
        xs, ys = w["xs"], w["ys"]
        p.x[:nf] += dt * vx
        p.y[:nf] += dt * vy
        p.x[nf:] = xs[nf:]
        p.y[nf:] = ys[nf:]
        p.vx[:nf] = vx
        p.vy[:nf] = vy
        wrap(p.x, p.y, st.origin, st.period)
