"""The kick-drift-kick base of the explicit schemes (wcsph, edac, tvf, and sphlab-deltaplus).

One step (velocity Verlet, the leapfrog in its kick-drift-kick form):

    v^(n+1/2) = v^n + dt/2 a(x^n, v^n)           kick
    x^(n+1) = x^n + dt v^(n+1/2)                  drift (each scheme's: its density, its v~)
    v^(n+1) = v^(n+1/2) + dt/2 a(x^(n+1), ...)    kick

The end-of-step acceleration is kept for the next step's first kick (``fresh``). A kick adds
half a step of the last force evaluation's acceleration (``self.work["ax"]``, ``["ay"]``) and
the scene's predictor terms; the force bound dt <= 0.25 sqrt(h / |a|max) (Monaghan 1992, ARAA
30, 543) depends on the flow, so it is checked on every force evaluation and ends the run as
'unstable', naming the bound. ``h_min`` is the kernel's shortest axis scale.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import Unstable
from . import Scheme

FORCE = 0.25  # the force bound's literature constant


class KickDriftKick(Scheme):
    """A scheme with ``params.mach`` stepped by kick-drift-kick: a subclass gives ``forces``,
    ``drift`` and ``relax`` (``relax_damped``, say), and ``self.work``, a dict of arrays with
    the fluid's accelerations ``ax``, ``ay``."""

    def prepare(self, st) -> None:
        """The explicit schemes' constants: the dt bounds checked, rho0, the sound speed c, the
        kernel's shortest axis scale (the bounds' h) and its geometric mean (alpha beta = h^2);
        a subclass adds its work arrays and ends with the summation density."""
        k = st.kernel
        self.refuse_time_step(st)
        self.rho0 = self.reference_density(st)
        self.c = st.scene.sound_speed_scale(st.viscosity.nu) / self.params.mach
        self.h_min = min(k.axes())
        self.h_mean = math.sqrt(k.axes()[0] * k.axes()[1])
        self.fresh = False  # whether work ax, ay hold the acceleration of the current state

    def reset_acceleration(self) -> None:
        """Forget the cached end-of-step acceleration: the next step evaluates it afresh."""
        self.fresh = False

    def begin_step(self, st, at_rest: bool) -> None:
        """Called first in every step (the relaxation's too); nothing here."""

    def forces(self, st, at_rest: bool) -> None:
        """The acceleration at the current state into work ``ax``, ``ay``; then
        ``check_force_bound(st)``, and ``self.fresh = True`` (the next step's first kick
        reuses it)."""
        raise NotImplementedError

    def drift(self, st, dt: float, at_rest: bool) -> None:
        """x^(n+1) from the half-kicked velocities (and whatever the scheme updates with it)."""
        raise NotImplementedError

    def step(self, st, at_rest: bool = False) -> None:
        """One kick-drift-kick step; ``at_rest`` (the relaxation) stops the walls and drops the
        viscous and scene terms."""
        dt = self.params.dt
        self.begin_step(st, at_rest)
        self.set_walls(st, st.t + dt, at_rest)
        if not self.fresh:
            self.forces(st, at_rest)
        self.kick(st, 0.5 * dt, at_rest)
        self.drift(st, dt, at_rest)
        self.forces(st, at_rest)
        self.kick(st, 0.5 * dt, at_rest)
        st.t += dt
        st.step += 1

    def check_force_bound(self, st) -> None:
        w = self.work
        a2 = float(np.max(w["ax"] * w["ax"] + w["ay"] * w["ay"])) if st.nf else 0.0
        if not a2 > 0.0:  # at rest, or NaN (left to the stability monitor)
            return
        bound = FORCE * math.sqrt(self.h_min / math.sqrt(a2))
        if self.params.dt > bound:
            raise Unstable(f"scheme.dt = {self.params.dt:g} exceeds the {self.name} force bound "
                           f"{FORCE} sqrt(h / |a|max) = {bound:.3g} (|a|max = {math.sqrt(a2):.3g},"
                           f" h = {self.h_min:g}) at step {st.step} (t = {st.t:g})")

    def kick(self, st, half: float, at_rest: bool) -> None:
        p, nf, w = st.p, st.nf, self.work
        vx, vy = p.vx[:nf], p.vy[:nf]
        vx += half * w["ax"]
        vy += half * w["ay"]
        if not at_rest:
            st.scene.predictor(st, vx, vy, half)

    def relax_damped(self, st, steps: int) -> None:
        """Steps at rest, the fluid's velocities damped by ``params.relax_damping`` after each
        and zeroed at the end; st.t and st.step are left as they were, and the next step
        evaluates its forces afresh (the velocities, and soon the walls, change before t = 0)."""
        p, nf = st.p, st.nf
        t, step = st.t, st.step
        self.fresh = False
        try:
            for _ in range(steps):
                self.step(st, at_rest=True)
                p.vx[:nf] *= 1.0 - self.params.relax_damping
                p.vy[:nf] *= 1.0 - self.params.relax_damping
            p.vx[:nf] = 0.0
            p.vy[:nf] = 0.0
        finally:
            self.fresh = False
            st.t, st.step = t, step
