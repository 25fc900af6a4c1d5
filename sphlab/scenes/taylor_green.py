"""The Taylor-Green vortex: a doubly periodic box with no walls, the standard SPH viscosity test.

    u = -U e^(-b t) cos(k x) sin(k y),   v = U e^(-b t) sin(k x) cos(k y),
    k = 2 pi / L,   b = 2 nu k^2 = 8 pi^2 nu / L^2,

an exact solution of the Navier-Stokes equations (with p = -rho U^2 e^(-2 b t)
(cos 2kx + cos 2ky) / 4), so a scheme's viscosity shows in the decay rate of the amplitude
alone, with no wall to place. The profile is the mode's amplitude across the box: particles
binned in y, each bin's mean of -2 u cos(k x) (A(t) sin(k y) for the exact field). At every
sample the amplitude A(t) is the least-squares projection of that profile on sin(k y).

Start: ``start: glass`` (the default) displaces the lattice by ``glass_jitter`` and lets the
scheme's relaxation at rest settle it into a disordered, uniform distribution; ``start:
lattice`` keeps the square lattice (displaced by ``jitter``), which reorganises under the
vortex's first strain (scenes/base.py, PeriodicSceneParams).

Frame: ``frame_velocity`` Uf adds a uniform velocity along x to the fluid at t = 0 (after the
relaxation), u = Uf + u_TG(x - Uf t, y). The profile is taken in the co-moving frame: each
particle's -2 (u - Uf) cos(k (x - Uf t)), the mode advected with the frame, so a Galilean
invariant scheme reads the same A(t) at every Uf; the streamline direction the ``scene``
orientation follows is the co-moving one.

Metrics (b_fit: the fitted decay rate, -d log A / dt over the fit window):

    nu_eff, nu_eff_ratio, nu_excess   the decay rate of A over t >= ``fit_from`` (default one
                                      eddy turnover, L / U) until A falls below
                                      ``fit_min_amplitude`` A(0) (``decay_fit_until``):
                                      nu_eff = b_fit L^2 / (8 pi^2) (nu_num if inviscid);
                                      nu_decay is the same number, given whatever the rms
    decay_fit_rms                     rms of log A about the fitted line (a decay that is not
                                      exponential is no viscosity: no nu_eff above fit_max_rms)
    nu_decay_early, nu_decay_late     the same fit on the early and on the late half (in time)
                                      of the fit window, each given when its half holds at
                                      least 3 samples: equal for an exponential decay; a decay
                                      that is not exponential shows its rate per window
    amplitude_loss_early              1 - A(L/U) / (A(0) e^(-b_fit L / U)): the amplitude lost
                                      in the first eddy turnover beyond the run's own decay
                                      rate (a lattice reorganising under the strain, an
                                      acoustic start-up); with the fit, so not given without it
    amplitude_intercept               the fitted line at t = 0 over A(0): the same loss, read
                                      from the later decay
    mode_rms                          rms of a profile about A sin(k y), over A: how far the
                                      flow has left the Taylor-Green mode; the last profile
                                      whose A is still above ``fit_min_amplitude`` A(0) (later
                                      ones are the noise floor over a vanishing A)

The exact pressure at t = 0 is the scene's ``initial_pressure``: a scheme with a pressure state
of its own (edac) starts from it; the others (wcsph, tvf: pressure from the density; density
homogenisation) start from their own equilibrium at rest and see an acoustic start-up
(docs/results.md).
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from ..diagnostics.profiles import bin_edges, bin_profile
from ..particles import Particles
from ..space import Domain
from .base import (PeriodicSceneParams, Scene, periodic_length_problems, square_lattice,
                   start_jitter)
from .rayleigh import with_ratio


class TaylorGreenParams(PeriodicSceneParams):
    # Box side L in units of the paper's h: 50 gives PySPH's 50 particles per side at dx = 1.
    length: float = Field(50.0, gt=0, description="side L of the periodic box")
    u0: float = Field(1.0, gt=0, description="initial amplitude U")
    # The decay fit's window starts here; null: one eddy turnover, L / U.
    fit_from: float | None = Field(None, ge=0, description="start of the decay fit; null: L/U")
    # The fit stops where A falls below this fraction of A(0): below it the particles' own
    # velocity noise (a few per cent of U) is what the projection measures.
    fit_min_amplitude: float = Field(0.05, gt=0, lt=1, description="end of the decay fit, A/A(0)")
    # An exponential decay fits log A to ~1e-3; a vortex breaking up departs by 0.1 and more.
    fit_max_rms: float = Field(0.05, gt=0, description="largest rms of log A read as nu")
    # A glass: no square lattice to reorganise under the first strain (module docstring).
    start: Literal["lattice", "glass"] = Field(
        "glass", description="initial particles: jittered lattice, or a glass (the lattice "
        "displaced by glass_jitter, then relaxed)")


class TaylorGreen(Scene):
    name = "taylor_green"
    description = "Taylor-Green vortex in a doubly periodic box: viscosity without walls"
    Params = TaylorGreenParams
    default_t_end = 250.0  # five eddy turnovers L / U at L = 50, PySPH's t = 5
    default_sample_every = 5.0
    # binned on a disordered start (a glass, or a lattice reorganising under the first strain)
    # the mode's profile is noisier than a channel's; noise_final and the fit say if it stays
    monitor_defaults: ClassVar[dict] = {"max_noise": 0.15}
    boostable: ClassVar[bool] = True  # scene.frame_velocity: the module docstring's "Frame"

    @property
    def k(self) -> float:
        return 2.0 * np.pi / self.params.length

    def _n(self) -> int:
        return max(int(round(self.params.length / self.params.dx)), 2)

    def lattice_spacing(self) -> tuple[float, float]:
        d = self.params.length / self._n()
        return d, d

    def check(self, plugins: dict) -> list[str]:
        """The box must hold the neighbour search twice along each axis (minimum image); in a
        moving frame the ``scene`` orientation needs the time (the mode is advected), which
        the strategy does not give :meth:`streamline_angle`."""
        problems = periodic_length_problems(self.params.length, plugins, "periodic box")
        orientation = plugins.get("orientation")
        if self.frame()[0] != 0.0 and getattr(orientation, "name", "") == "scene":
            problems.append(f"scene.frame_velocity: {self.frame()[0]:g} cannot be used with "
                            f"orientation 'scene': the streamlines move with the frame, and the "
                            f"strategy does not pass the time to scene.streamline_angle; use "
                            f"frame_velocity 0 or another orientation")
        return problems

    def build(self, kernel, rng):
        prm, n = self.params, self._n()
        L = prm.length
        d = L / n
        x, y = square_lattice(0.0, L, n, 0.0, L, n)
        jit = start_jitter(prm)
        x = (x + rng.uniform(-jit, jit, x.size) * d) % L
        y = (y + rng.uniform(-jit, jit, y.size) * d) % L
        p = Particles.allocate(x.size)
        p.x[:], p.y[:] = x, y
        p.m[:] = d * d
        p.rho[:] = 1.0
        return p, x.size, Domain((0.0, 0.0), (L, L), (True, True))

    def initial_velocity(self, p, nf):
        """The mode, plus the frame's uniform velocity along x (``frame_velocity``)."""
        k, U = self.k, self.params.u0
        x, y = p.x[:nf], p.y[:nf]
        p.vx[:nf] = self.frame()[0] - U * np.cos(k * x) * np.sin(k * y)
        p.vy[:nf] = U * np.sin(k * x) * np.cos(k * y)

    def initial_pressure(self, p, nf, rho0):
        """The exact pressure at t = 0, p = -rho0 U^2 (cos 2kx + cos 2ky) / 4: the pressure
        that balances the vortex's centripetal acceleration, lowest at the vortex centres."""
        k, U = self.k, self.params.u0
        x, y = p.x[:nf], p.y[:nf]
        return -rho0 * U * U * (np.cos(2.0 * k * x) + np.cos(2.0 * k * y)) / 4.0

    def reference_speed(self) -> float:
        return self.params.u0

    def streamline_angle(self, x, y, t: float = 0.0):
        """The direction of the exact velocity in the co-moving frame at time t (the mode
        advected by ``frame_velocity``; any branch: an axis is defined mod pi)."""
        k, xi = self.k, np.asarray(x, float) - self.frame()[0] * t
        return np.arctan2(np.sin(k * xi) * np.cos(k * y), -np.cos(k * xi) * np.sin(k * y))

    def viscous_mode(self, st):
        """The mode at every particle in the co-moving frame, u = (-cos k xi sin k y,
        sin k xi cos k y) with xi = x - Uf t, and its exact Laplacian -2 k^2 u: the field whose
        decay the decay estimator reads (sphlab.diagnostics.operator_moment)."""
        k, p = self.k, st.p
        xi = p.x - self.frame()[0] * st.t
        ux, uy = -np.cos(k * xi) * np.sin(k * p.y), np.sin(k * xi) * np.cos(k * p.y)
        return ux, uy, -2.0 * k * k * ux, -2.0 * k * k * uy

    def profile(self, st):
        """Each particle's -2 (u - Uf) cos(k (x - Uf t)), binned in y: the mode's profile in
        the frame moving at Uf (``frame_velocity``), where the mode stands still."""
        nf, p = st.nf, st.p
        uf = self.frame()[0]
        edges = bin_edges(0.0, self.params.length, self.lattice_spacing()[1])
        phase = np.cos(self.k * (p.x[:nf] - (uf * st.t if uf else 0.0)))
        centers, mean, _ = bin_profile(p.y[:nf], -2.0 * (p.vx[:nf] - uf) * phase, edges)
        return centers, mean

    def amplitude(self, y, profile) -> float:
        """Least-squares A of profile = A sin(k y) over the finite bins."""
        s = np.sin(self.k * np.asarray(y, float))
        ok = np.isfinite(profile)
        return float(np.sum(s[ok] * profile[ok]) / np.sum(s[ok] ** 2))

    @staticmethod
    def _amplitude_at(t, amp, when):
        """A(when) from the samples around it, log-linear (exact for a decaying mode): a time
        step that does not divide the sample interval (WCSPH's dt = 0.015) never lands on it."""
        if t.size < 2 or not t[0] <= when <= t[-1] * (1.0 + 1e-9):
            return None
        j = min(int(np.searchsorted(t, when)), t.size - 1)
        if np.isclose(t[j], when, rtol=1e-9, atol=1e-12):
            return float(amp[j])
        i = max(j - 1, 0)
        if amp[i] <= 0 or amp[j] <= 0:
            return float(np.interp(when, t[i:j + 1], amp[i:j + 1]))
        w = (when - t[i]) / (t[j] - t[i])
        return float(np.exp((1.0 - w) * np.log(amp[i]) + w * np.log(amp[j])))

    @staticmethod
    def _fit(t, amp):
        """(slope, intercept, rms) of the least-squares line through log A."""
        slope, icpt = np.polyfit(t, np.log(amp), 1)
        rms = float(np.sqrt(np.mean((np.log(amp) - (icpt + slope * t)) ** 2)))
        return float(slope), float(icpt), rms

    def measure(self, run):
        samples, nu = run.samples, run.nu
        prm = self.params
        L, U = prm.length, prm.u0
        t = np.array([s[0] for s in samples])
        amp = np.array([self.amplitude(s[1], s[2]) for s in samples])
        turn = L / U
        to_nu = L ** 2 / (8.0 * np.pi ** 2)  # nu = b L^2 / (8 pi^2)
        out, warnings = {"nu": nu, "amplitude_final": amp[-1] / amp[0]}, []
        above = np.flatnonzero(np.abs(amp) >= prm.fit_min_amplitude * abs(amp[0]))
        last = int(above[-1]) if above.size else t.size - 1
        resid = samples[last][2] - amp[last] * np.sin(self.k * samples[last][1])
        spread = float(np.sqrt(np.nanmean(resid ** 2)))
        out["mode_rms"] = spread / abs(amp[last]) if amp[last] else None
        a_turn = self._amplitude_at(t, amp, turn)
        if a_turn is None:
            warnings.append(f"no amplitude_loss_early: the samples do not reach one eddy "
                            f"turnover t = L/U = {turn:g} (run.t_end)")
        start = (turn if prm.fit_from is None else prm.fit_from) * (1.0 - 1e-9)
        # from the start on, up to the first sample whose amplitude is below the noise floor
        low = np.flatnonzero(amp < prm.fit_min_amplitude * amp[0])
        use = (t >= start) & (np.arange(t.size) < (low[0] if low.size else t.size))
        if nu <= 0:
            warnings.append("no nu_eff: the fluid is inviscid (viscosity.nu = 0); the decay of "
                            "A is all numerical (amplitude_final)")
        if use.sum() < 3:
            warnings.append(f"no decay fit: fewer than 3 samples at t >= {start:g} before A "
                            f"falls below {prm.fit_min_amplitude:g} A(0) (raise run.t_end, or "
                            f"lower run.sample_every)")
            if a_turn is not None:
                warnings.append("no amplitude_loss_early: it is read against the fitted decay "
                                "rate, and there is no decay fit")
            out["warnings"] = warnings
            return out
        tw, aw = t[use], amp[use]
        slope, icpt, rms = self._fit(tw, aw)
        out["decay_fit_rms"] = rms
        out["decay_fit_until"] = float(tw[-1])
        out["amplitude_intercept"] = float(np.exp(icpt) / amp[0])
        if a_turn is not None:  # against the run's own rate b_fit = -slope
            out["amplitude_loss_early"] = float(1.0 - a_turn / (amp[0] * np.exp(slope * turn)))
        nu_fit = -slope * to_nu
        out["nu_decay"] = float(nu_fit)
        # the rate per window: the early and the late half (in time) of the fit window
        mid = 0.5 * (tw[0] + tw[-1])
        tol = 1e-9 * max(abs(mid), 1.0)
        for name, half in (("nu_decay_early", tw <= mid + tol), ("nu_decay_late", tw >= mid - tol)):
            if half.sum() >= 3:
                out[name] = float(-self._fit(tw[half], aw[half])[0] * to_nu)
            else:
                warnings.append(f"no {name}: fewer than 3 samples in its half of the decay "
                                f"fit window t = {tw[0]:g} .. {tw[-1]:g} (lower run.sample_every)")
        if nu <= 0:
            out["nu_num"] = float(nu_fit) if rms <= prm.fit_max_rms else None
        else:
            good = rms <= prm.fit_max_rms
            with_ratio(out, "nu_eff", nu_fit if good else None, nu, "nu_eff_ratio", "nu_excess")
            if not good:
                out["nu_eff_flag"] = "not exponential"
                warnings.append(f"nu_eff: not given: log A departs from a straight line by "
                                f"{rms:.3g} rms, above scene.fit_max_rms = {prm.fit_max_rms:g} "
                                f"(the vortex is not decaying as one mode)")
        out["warnings"] = warnings
        return out
