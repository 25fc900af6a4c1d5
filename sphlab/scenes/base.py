"""The scene contract and the lattice helpers the scenes share.

A scene is what a run simulates: it builds the particles (fluid first, then the walls, as
:class:`Wall` groups), sets the fluid's velocity at t = 0, moves its walls, may add terms to the
predictor, bins the profile it is measured by, and turns a finished run (:class:`RunRecord`)
into metrics; a scene may also give the initial pressure field that goes with its
initial velocity. docs/plugins.md walks through writing one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Literal

import numpy as np
from pydantic import Field

from ..registry import Params, Plugin


@dataclass(frozen=True)
class Wall:
    """One wall of a scene: which wall particles form it and how it moves.

    ``index`` is a slice of the particle arrays (wall particles follow the fluid); the
    particles' unit normals (``p.nx``, ``p.ny``, pointing into the fluid) and no-slip flags
    (``p.noslip``, equal to ``noslip``) are set by :meth:`Scene.build`. ``velocity(t0, t1)``
    gives the wall's velocity (vx, vy) over the step from t0 to t1: the wall particles carry it
    and, if ``moves``, move by it; None: the wall stays at rest. ``moves = False`` is a wall
    that slides along itself, such as a cavity's lid: its particles carry the velocity into the
    pair terms and stay where they were built (:meth:`sphlab.state.State.hold_walls`).
    """

    name: str
    index: slice
    noslip: bool
    velocity: Callable[[float, float], tuple[float, float]] | None = None
    moves: bool = True


@dataclass
class RunRecord:
    """What a finished run hands to :meth:`Scene.measure`.

    ``samples``: [(t, bin centres, binned velocity), ...] from t = 0 on (the scene's
    :meth:`Scene.profile` at every sample); ``nu``: the viscosity operator's nu; ``timeseries``: one dict per sample (the run's
    diagnostics: t, kinetic energy, momenta, density error, ...); ``state``: the final State
    (particles, neighbour list, kernel tensors); ``plugins``: family -> the run's plugin
    instances, with their resolved parameters (``plugins["scheme"].dt``, ...); ``profiles``:
    the scene's :meth:`Scene.extra_profiles` by name, at the same times as ``samples``.
    """

    samples: list
    nu: float = 0.0  # the kinematic viscosity of the run's viscosity operator (0: inviscid)
    timeseries: list = field(default_factory=list)
    state: Any = None
    plugins: dict = field(default_factory=dict)
    profiles: dict = field(default_factory=dict)  # name -> [(t, centres, values), ...]

    @property
    def times(self) -> np.ndarray:
        return np.array([s[0] for s in self.samples])


class SceneParams(Params):
    # Initial particle spacing (the paper: h = spacing = 1; other h/dx go through kernel.h).
    dx: float = Field(1.0, gt=0, description="initial particle spacing")
    # Random displacement of the initial lattice, as a fraction of dx, before relaxation.
    jitter: float = Field(0.05, ge=0, lt=0.5, description="lattice jitter (fraction of dx)")
    # A Galilean boost: a uniform velocity along x added to the fluid and to every wall at
    # t = 0. Profiles and measures are taken in the frame moving with it, so a scheme that is
    # Galilean invariant reads the same at every value (only scenes with ``boostable``).
    frame_velocity: float = Field(0.0, description="uniform velocity along x of the frame "
                                  "the flow is set in (fluid and walls)")


class PeriodicSceneParams(SceneParams):
    """The start of a wall-free periodic scene (the Taylor-Green box): from the jittered
    lattice (``start: lattice``, displaced by ``jitter``), or from a glass (``start: glass``):
    the lattice displaced by ``glass_jitter`` (a large fraction of dx, in place of ``jitter``),
    which the scheme's own relaxation at rest (``scheme.relax_steps``) then settles into a
    disordered distribution of uniform density. A square lattice in a shear flow reorganises
    under the first strain (a transient in the measured decay); a relaxed glass has no lattice
    to lose. :func:`start_jitter` gives the displacement a scene builds with."""

    start: Literal["lattice", "glass"] = Field(
        "lattice", description="initial particles: jittered lattice, or a glass (the lattice "
        "displaced by glass_jitter, then relaxed)")
    glass_jitter: float = Field(0.45, ge=0, lt=0.5, description="lattice displacement of a "
                                "glass start before the relaxation (fraction of dx)")


def start_jitter(params) -> float:
    """The uniform displacement of the initial lattice (a fraction of dx, on each axis) before
    the relaxation: ``glass_jitter`` for a glass start, ``jitter`` otherwise."""
    if getattr(params, "start", "lattice") == "glass":
        return float(params.glass_jitter)
    return float(params.jitter)


class Scene(Plugin):
    family = "scene"
    Params = SceneParams
    # The paper's duration and a sampling cadence that resolves the profile's evolution.
    default_t_end: ClassVar[float] = 100.0
    default_sample_every: ClassVar[float] = 10.0
    # What the profile is a function of, for tables and figures: "y" or "r".
    profile_coord: ClassVar[str] = "y"
    # The paper's figure this scene's profile plot corresponds to.
    paper_figure: ClassVar[str] = ""
    # The stability monitor's bounds for this scene's flow (run.monitor keys, e.g. a profile
    # that is noisier by nature: {"max_noise": 0.1}); a bound the config sets wins.
    monitor_defaults: ClassVar[dict] = {}
    # The walls, set by build (fluid particles come first, walls after, grouped by wall).
    walls: tuple = ()
    # Whether the scene implements ``scene.frame_velocity`` (its flow, walls, profile and
    # measures in the moving frame); a scene that does not refuses a non-zero value.
    boostable: ClassVar[bool] = False

    def duration(self, plugins: dict) -> tuple[float, float]:
        """(t_end, sample_every) of a run whose config leaves them out, from the run's plugins
        (``plugins["viscosity"].nu``: a diffusion time L^2 / nu, say). Default: the class's
        ``default_t_end`` and ``default_sample_every``."""
        return self.default_t_end, self.default_sample_every

    def frame(self) -> tuple[float, float]:
        """The velocity (vx, vy) of the frame the flow is set in (``scene.frame_velocity``):
        what the profile, the measures and the stability monitor subtract."""
        return float(getattr(self.params, "frame_velocity", 0.0)), 0.0

    def build(self, kernel, rng: np.random.Generator):
        """(particles with fluid first, number of fluid particles, domain); sets
        :attr:`walls`, one :class:`Wall` per wall, whose slices cover the wall particles."""
        raise NotImplementedError

    def initial_velocity(self, p, nf: int) -> None:
        """Set the fluid's velocity at t = 0 (after the relaxation)."""

    def initial_pressure(self, p, nf: int, rho0: float) -> np.ndarray | None:
        """The fluid's pressure at t = 0 that goes with :meth:`initial_velocity`, at the fluid
        particles' positions ``p.x[:nf]``, ``p.y[:nf]`` (an array of nf values, relative to the
        uniform pressure of the fluid at rest; ``rho0`` is the scheme's reference density), or
        None (the default): no known field, and a scheme with a pressure state starts from its
        own equilibrium at rest. A scheme that takes it (edac) adds it at the first step of
        the flow, after the relaxation at rest, which the field would stir."""
        return None

    def set_walls(self, st, t0: float, t1: float) -> None:
        """The wall particles' velocities for the step from t0 to t1: each :class:`Wall`'s
        ``velocity(t0, t1)`` (walls without one stay at rest)."""
        p = st.p
        for wall in self.walls:
            if wall.velocity is not None:
                p.vx[wall.index], p.vy[wall.index] = wall.velocity(t0, t1)

    def predictor(self, st, vx, vy, dt: float) -> None:
        """Scene-level predictor terms, added to the fluid's v^(0) in place (default: none)."""

    def reference_speed(self) -> float:
        return 1.0

    def sound_speed_scale(self, nu: float) -> float:
        """The speed that the explicit schemes' sound speed is set against, c = it /
        scheme.mach (``nu``: the run's viscosity); by default :meth:`reference_speed`. A slow
        viscous flow can return a larger one (Morris, Fox & Zhu 1997 ask c^2 to exceed
        nu U / L as well as U^2, over the density variation allowed) without changing the
        speed the monitor and the profile noise are measured in."""
        return self.reference_speed()

    def streamline_angle(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Angle from x of the reference flow's streamline at each (x, y) (any branch, mod pi).

        For the ``scene`` orientation strategy; a scene without an analytic streamline has none.
        """
        raise NotImplementedError(
            f"scene {self.name!r} has no analytic streamline direction, which the 'scene' "
            f"orientation needs; use orientation 'mean_flow', 'velocity', 'shear' or 'fixed'")

    def profile(self, st) -> tuple[np.ndarray, np.ndarray]:
        """Bin centres and the binned streamwise (or azimuthal) velocity of the fluid."""
        raise NotImplementedError

    def extra_profiles(self, st) -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
        """Further binned fields of the fluid at each sample, by name (lower case, digits and
        underscores): (coordinate, bin centres, values), such as the cross-stream velocity
        v(x). They reach :meth:`measure` as ``run.profiles[name]`` = [(t, centres, values),
        ...] and a run's directory as profiles_<name>.csv. Default: none."""
        return {}

    def shear_axes(self, x: np.ndarray, y: np.ndarray) -> tuple:
        """(sx, sy, ex, ey) at each (x, y): unit vectors of the flow's shear direction s and of
        its flow direction e, along which the viscous operator's second moment is measured
        (:mod:`sphlab.diagnostics.operator_moment`). Default: shear across y, flow along x."""
        zero, one = np.zeros_like(x, dtype=float), np.ones_like(x, dtype=float)
        return zero, one, one, zero

    def viscous_mode(self, st) -> tuple | None:
        """A smooth velocity field of the whole scene and its exact Laplacian, (vx, vy, lx, ly)
        for every particle, on which the operator is measured instead of the quadratic of
        :meth:`shear_axes` (a periodic box's own mode, which has no quadratic); default None."""
        return None

    def planes(self, st, values: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """(centres, means) of a fluid-particle field binned as :meth:`profile` bins the
        velocity (the channels' planes); default None: the scene has no planes."""
        return None

    def escaped(self, st) -> int:
        """Number of fluid particles that left the fluid region through a wall."""
        return 0

    def measure(self, run: RunRecord) -> dict:
        """Scene metrics of a finished run (its samples, time series, final state and plugins).
        A key ``warnings`` (a list of strings) joins the run's warnings; a metric the run
        cannot give is left out, with a ``<metric>_flag`` saying why (docs/plugins.md)."""
        return {}

    def lattice_spacing(self) -> tuple[float, float]:
        """(dx, dy) of the scene's ideal rectangular lattice (the annulus: along and across
        its rings), on which rho0 and the corrector's stability bound are evaluated."""
        return self.params.dx, self.params.dx

    def lattice_density(self, kernel) -> float:
        """Summation density of an interior particle of the scene's ideal lattice."""
        return lattice_density(kernel, *self.lattice_spacing())


def periodic_length_problems(length: float, plugins: dict, what: str) -> list[str]:
    """A periodic length must hold the neighbour search twice: the minimum image of
    sphlab.space finds one image of each neighbour only if length >= 2 (radius + skin)."""
    from ..schemes import DEFAULT_SKIN

    kernel, scheme = plugins.get("kernel"), plugins.get("scheme")
    if kernel is None:
        return []
    skin = scheme.skin if scheme is not None else DEFAULT_SKIN
    need = 2.0 * (kernel.radius + skin)
    if length >= need:
        return []
    return [f"scene.length: {length:g} is too short for kernel {kernel.name!r}: the {what} "
            f"must be at least 2 (kernel radius {kernel.radius:g} + neighbour skin {skin:g}) "
            f"= {need:g}; raise scene.length or lower kernel.h"]


def lattice_density(kernel, dx: float, dy: float) -> float:
    """sum_b m_b W(r_b) over an infinite dx-by-dy lattice (m = dx dy), major axis along x."""
    n = int(np.ceil(kernel.radius / min(dx, dy))) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij")
    a, b = kernel.axes()
    # q = |G r| with G = diag(1/a, 1/b): the shape is called from Python on plain floats, never
    # handed to a compiled function as an argument (which would defeat numba's disk cache).
    q = np.hypot(i * dx / a, j * dy / b).ravel()
    w = sum(kernel.shape(float(qk)) for qk in q) * kernel.sigma / (a * b)
    return float(w * dx * dy)


def square_lattice(x0, x1, nx, y0, y1, ny):
    """Cell-centred lattice of nx by ny points filling [x0, x1] x [y0, y1]."""
    xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
    ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return X.ravel(), Y.ravel()
