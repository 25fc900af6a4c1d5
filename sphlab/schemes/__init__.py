"""Schemes: how a state advances by one time step (the paper's density homogenisation, ...)."""

from typing import ClassVar

from ..errors import UserError
from ..registry import Plugin


class Scheme(Plugin):
    family = "scheme"
    # Families whose plugins a scheme cannot use, with the reason (checked when a run is set up).
    incompatible: ClassVar[dict] = {}
    # The neighbour-list skin of a scheme without a ``skin`` parameter (a length, in the scene's
    # units like scene.dx): lists are reused until a particle has moved half of it.
    default_skin: ClassVar[float] = 0.3
    # The target (or reference) density; :meth:`prepare` sets it, from the scene's lattice.
    rho0: float = 1.0

    @property
    def dt(self) -> float:
        return self.params.dt

    @property
    def skin(self) -> float:
        """The neighbour-list skin this scheme runs with (its ``skin`` parameter, if it has one)."""
        return getattr(self.params, "skin", self.default_skin)

    def prepare(self, state) -> None:
        """Called once before the first step (e.g. to set the target density)."""

    def time_step_bounds_for(self, scene, kernel, viscosity) -> dict[str, tuple[float, str]]:
        """The static bounds on ``scheme.dt`` from the plugins alone, name -> (value, the
        formula with its numbers); none by default. An explicit scheme lists its CFL and
        viscous bounds here, and :meth:`check` and :meth:`refuse_time_step` refuse a dt above
        any of them, so that a run takes the dt it was asked for."""
        return {}

    def time_step_problems(self, scene, kernel, viscosity) -> list[str]:
        """One line per static time-step bound that scheme.dt exceeds (empty: dt is fine)."""
        dt = self.params.dt
        mach = " or raise scheme.mach" if hasattr(self.params, "mach") else ""
        return [f"scheme.dt: {dt:g} exceeds the {self.name} {name} time-step bound {value:.4g}"
                f" = {why}; lower scheme.dt" + (mach if name == "CFL" else "")
                for name, (value, why) in self.time_step_bounds_for(scene, kernel,
                                                                    viscosity).items()
                if dt > value]

    def check(self, plugins: dict) -> list[str]:
        """The static time-step bounds, so that `sphlab validate` and studies refuse early."""
        if not {"scene", "kernel", "viscosity"} <= plugins.keys():
            return []
        return self.time_step_problems(plugins["scene"], plugins["kernel"], plugins["viscosity"])

    def refuse_time_step(self, st) -> None:
        """Raise the time-step problems of the run's plugins as a UserError (from prepare)."""
        problems = self.time_step_problems(st.scene, st.kernel, st.viscosity)
        if problems:
            raise UserError(problems)

    def relax(self, state, steps: int) -> None:
        """Relax an initial lattice at rest into a homogeneous distribution."""

    def step(self, state) -> None:
        raise NotImplementedError

    def describe(self, state) -> dict:
        """Metrics of the scheme's own settings as this run resolved them (after prepare)."""
        return {}

    def summary(self, state) -> dict:
        """Metrics of the scheme's own work over the run (after the time loop, even a loop the
        monitor stopped): a projection scheme's solver iterations, say. Default: none."""
        return {}

    @staticmethod
    def begin_forces(st) -> None:
        """The pair geometry at the particles' current positions, before a force evaluation:
        the neighbour rows (rebuilt if a particle has moved too far), the orientation
        strategy's axes and the kernel tensors with the rows refined to them."""
        st.neighbors_at(st.p.x, st.p.y)
        st.orientation.update(st)
        st.update_tensor()

    @staticmethod
    def set_walls(state, t_next: float, at_rest: bool) -> None:
        """The wall particles' velocities for the step from ``state.t`` to ``t_next``: the
        scene's (the Rayleigh plate starts), or zero in the relaxation at rest."""
        if at_rest:
            state.p.vx[state.nf:] = 0.0
            state.p.vy[state.nf:] = 0.0
        else:
            state.scene.set_walls(state, state.t, t_next)
