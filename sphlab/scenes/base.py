"""The scene contract and the lattice helpers the scenes share."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field

from ..registry import Params, Plugin


class SceneParams(Params):
    # Initial particle spacing (the paper: h = spacing = 1; other h/dx go through kernel.h).
    dx: float = Field(1.0, gt=0, description="initial particle spacing")
    # Random displacement of the initial lattice, as a fraction of dx, before relaxation.
    jitter: float = Field(0.05, ge=0, lt=0.5, description="lattice jitter (fraction of dx)")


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

    def build(self, kernel, rng: np.random.Generator):
        """(particles with fluid first, number of fluid particles, domain)."""
        raise NotImplementedError

    def initial_velocity(self, p, nf: int) -> None:
        """Set the fluid's velocity at t = 0 (after the relaxation)."""

    def set_walls(self, st, t: float) -> None:
        """Wall particle velocities for the step that ends at time t (default: walls at rest)."""

    def predictor(self, st, vx, vy, dt: float) -> None:
        """Scene-level predictor terms, added to the fluid's v^(0) in place (default: none)."""

    def reference_speed(self) -> float:
        return 1.0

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

    def escaped(self, st) -> int:
        """Number of fluid particles that left the fluid region through a wall."""
        return 0

    def measure(self, samples: list, nu: float) -> dict:
        """Scene metrics from the sampled profiles [(t, centres, u), ...] at t = 0 and after."""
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
    from ..schemes import Scheme

    kernel, scheme = plugins.get("kernel"), plugins.get("scheme")
    if kernel is None:
        return []
    skin = scheme.skin if scheme is not None else Scheme.default_skin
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
