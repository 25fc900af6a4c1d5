"""The predictor-corrector base of the incompressible schemes (density homogenisation, projection
ISPH).

One step, on the fluid's velocities v (walls take the scene's):

    v* = v^n + dt a_visc(x^n) + the scene's terms      predict (explicit, dropped at rest)
    v^(n+1) = v* + the incompressibility correction     correct (the N density-homogenising
                                                        passes, or the pressure projection)
    x^(n+1) from v^n and v^(n+1)                        move (each scheme's update)

The relaxation before t = 0 runs the same step at rest: no explicit terms, walls stopped, the
fluid's velocities zeroed before every step and at the end, and every step starts at the same
st.t and st.step (the clock stands still: an orientation strategy that reads st.t sees no time
pass at rest).
"""

from __future__ import annotations

from . import Scheme


class PredictorCorrector(Scheme):
    """A subclass gives ``begin_step`` (the pair geometry, and the densities the explicit terms
    need), ``correct_velocities`` and ``move``, and work arrays ``vx``, ``vy``, ``ax``, ``ay``
    of the fluid's size."""

    def begin_step(self, st, at_rest: bool) -> None:
        """The pair geometry at the positions the step's operators use."""
        self.begin_forces(st)

    def predict(self, st, vx, vy) -> None:
        """v* = v^n + dt a_visc + the scene's terms, the fluid's velocities in place; the
        viscous term at the rows and densities ``begin_step`` left."""
        dt, w = self.params.dt, self.work
        if st.viscosity.active:
            gvx, gvy = st.wall_model.viscous_velocities(st)
            st.engine.viscous_acceleration(gvx, gvy, w["ax"], w["ay"])
            vx += dt * w["ax"]
            vy += dt * w["ay"]
        st.scene.predictor(st, vx, vy, dt)

    def correct_velocities(self, st, vx, vy, at_rest: bool) -> None:
        """v* -> v^(n+1) in place (the scheme's incompressibility)."""
        raise NotImplementedError

    def move(self, st, vx, vy, at_rest: bool) -> None:
        """x^(n+1) (fluid and walls) and v^(n+1) into the state, positions wrapped."""
        raise NotImplementedError

    def step(self, st, at_rest: bool = False) -> None:
        """One predictor-corrector step; ``at_rest`` (the relaxation) stops the walls and drops
        the explicit terms."""
        p, nf, w = st.p, st.nf, self.work
        self.set_walls(st, st.t + self.params.dt, at_rest)
        self.begin_step(st, at_rest)
        vx, vy = w["vx"], w["vy"]
        vx[:] = p.vx[:nf]
        vy[:] = p.vy[:nf]
        if not at_rest:
            self.predict(st, vx, vy)
        self.correct_velocities(st, vx, vy, at_rest)
        self.move(st, vx, vy, at_rest)
        st.t += self.params.dt
        st.step += 1

    def relax(self, st, steps: int) -> None:
        """``steps`` steps at rest, the fluid's velocities zeroed before each and at the end;
        each step starts at st.t and st.step as they were."""
        p, nf = st.p, st.nf
        t, step = st.t, st.step
        for _ in range(steps):
            p.vx[:nf] = 0.0
            p.vy[:nf] = 0.0
            self.step(st, at_rest=True)
            st.t, st.step = t, step
        p.vx[:nf] = 0.0
        p.vy[:nf] = 0.0
