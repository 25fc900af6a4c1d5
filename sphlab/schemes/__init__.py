"""Schemes: how a state advances by one time step (the paper's density homogenisation, ...)."""

from typing import ClassVar

from pydantic import Field, model_validator

from ..errors import UserError
from ..registry import Params, Plugin


DEFAULT_SKIN = 0.3  # SchemeParams.skin's default, also where no scheme is given yet


class SchemeParams(Params):
    """What the engine reads from every scheme's parameters; a scheme's own model derives from
    it and redeclares a field to give it its own default (the contract since plugin API 2)."""

    dt: float = Field(gt=0, description="time step (h/U)")
    # null: the summation density of the scene's ideal lattice, so that the lattice at rest
    # is in equilibrium whatever the kernel
    rho0: float | None = Field(None, gt=0, description="reference density; null: lattice value")
    relax_steps: int = Field(100, ge=0, description="relaxation steps before t = 0")
    # A length in the scene's units (like scene.dx, not scaled by kernel.h): neighbour lists
    # are reused until a particle has moved skin / 2.
    skin: float = Field(DEFAULT_SKIN, ge=0,
                        description="neighbour-list skin (a length, scene units)")

    @model_validator(mode="after")
    def _engine_bounds(self):
        """The bounds above also for a subclass that redeclares a field without them (pydantic
        replaces a redeclared field whole, constraints included)."""
        bad = [f"{k} must be {op} 0" for k, op, ok in (
            ("dt", ">", self.dt > 0), ("relax_steps", ">=", self.relax_steps >= 0),
            ("skin", ">=", self.skin >= 0),
            ("rho0", ">", self.rho0 is None or self.rho0 > 0)) if not ok]
        if bad:
            raise ValueError("; ".join(bad))
        return self


class Scheme(Plugin):
    family = "scheme"
    Params = SchemeParams
    params_base = SchemeParams
    # Families whose plugins a scheme cannot use, with the reason (checked when a run is set up).
    incompatible: ClassVar[dict] = {}
    # The target (or reference) density; :meth:`prepare` sets it, from the scene's lattice.
    rho0: float = 1.0

    @property
    def dt(self) -> float:
        return self.params.dt

    @property
    def skin(self) -> float:
        """The neighbour-list skin this scheme runs with."""
        return self.params.skin

    def reference_density(self, st) -> float:
        """``params.rho0``, or the summation density of the scene's ideal lattice."""
        rho0 = self.params.rho0
        return rho0 if rho0 is not None else st.scene.lattice_density(st.kernel)

    def prepare(self, state) -> None:
        """Called once before the first step (e.g. to set the target density)."""

    @staticmethod
    def summation_density(st, x, y) -> None:
        """Eq. 1 for every particle, walls included, at positions (x, y), into st.p.rho: the
        neighbour rows at (x, y) first (rebuilt if a particle has moved too far)."""
        st.neighbors_at(x, y)
        st.engine.summation_density(x, y)

    def density(self, st, x, y) -> None:
        """The scheme's density at (x, y) into st.p.rho; the summation density unless the
        scheme integrates its own."""
        self.summation_density(st, x, y)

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
