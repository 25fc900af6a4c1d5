"""The kick-drift-kick pieces the explicit schemes share (wcsph, edac, tvf).

A kick adds half a step of the last force evaluation's acceleration (``self._work["ax"]``,
``["ay"]``) and the scene's predictor terms; the force bound dt <= 0.25 sqrt(h / |a|max)
(Monaghan 1992, ARAA 30, 543) depends on the flow, so it is checked on every force evaluation
and ends the run as 'unstable', naming the bound. ``self.h_min`` is the kernel's shortest axis
scale, set by the scheme's ``prepare``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import Unstable

FORCE = 0.25  # the force bound's literature constant


class KickDriftKick:
    """Mixin for a scheme with ``params.dt``, ``h_min`` and work arrays ``ax``, ``ay``."""

    def _check_force_bound(self, st) -> None:
        w = self._work
        a2 = float(np.max(w["ax"] * w["ax"] + w["ay"] * w["ay"])) if st.nf else 0.0
        if not a2 > 0.0:  # at rest, or NaN (left to the stability monitor)
            return
        bound = FORCE * math.sqrt(self.h_min / math.sqrt(a2))
        if self.params.dt > bound:
            raise Unstable(f"scheme.dt = {self.params.dt:g} exceeds the {self.name} force bound "
                           f"{FORCE} sqrt(h / |a|max) = {bound:.3g} (|a|max = {math.sqrt(a2):.3g},"
                           f" h = {self.h_min:g}) at step {st.step} (t = {st.t:g})")

    def _kick(self, st, half: float, at_rest: bool) -> None:
        p, nf, w = st.p, st.nf, self._work
        vx, vy = p.vx[:nf], p.vy[:nf]
        vx += half * w["ax"]
        vy += half * w["ay"]
        if not at_rest:
            st.scene.predictor(st, vx, vy, half)


    def _relax_damped(self, st, steps: int) -> None:
        """Steps at rest, the fluid's velocities damped by ``params.relax_damping`` after each
        and zeroed at the end; st.t and st.step are left as they were, and the next step
        evaluates its forces afresh (the velocities, and soon the walls, change before t = 0)."""
        p, nf = st.p, st.nf
        t, step = st.t, st.step
        self._fresh = False
        try:
            for _ in range(steps):
                self.step(st, at_rest=True)
                p.vx[:nf] *= 1.0 - self.params.relax_damping
                p.vy[:nf] *= 1.0 - self.params.relax_damping
            p.vx[:nf] = 0.0
            p.vy[:nf] = 0.0
        finally:
            self._fresh = False
            st.t, st.step = t, step
