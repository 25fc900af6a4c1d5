"""Free vortex in a concentric annulus (paper Sec. 3.4, Figs. 14-15).

u_theta = C / r with C = 26, so u = 1 at the inner wall r = 26; slip walls inside and out. An
inviscid fluid keeps the free vortex; numerical viscosity drives it towards solid-body rotation,
u_t = nu_num (u_rr + u_r / r - u / r^2) with zero shear stress d(u/r)/dr = 0 at both walls.
Particles sit on concentric rings one spacing apart. The paper adds, "for faster convergence",
the centripetal acceleration's velocity dt * (-|v|^2 / r) along the outward radius to the
predictor; ``centripetal`` switches it.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from ..diagnostics import diffusion
from ..diagnostics.profiles import azimuthal_velocity, bin_edges, bin_profile
from ..particles import WALL, Particles
from ..space import Domain
from .base import Scene, SceneParams, Wall


# A drift of the profile's angular momentum beyond this is no longer round-off of the binning.
MAX_TORQUE_DRIFT = 0.005


class AnnulusParams(SceneParams):
    r_in: float = Field(26.0, gt=0, description="inner wall radius")
    # The paper does not print the outer radius: the smallest that leaves nu_num unchanged.
    r_out: float = Field(40.0, gt=0, description="outer wall radius")
    circulation: float = Field(26.0, gt=0, description="C of u_theta = C / r")
    centripetal: bool = Field(True, description="add the paper's centripetal predictor term")
    # Diffusion fits the annulus profiles to 0.006-0.033 U; above 0.05 U (the shear axes'
    # 0.07, with 15 % of the angular momentum lost) the profile is no diffusion profile.
    fit_max_rms: float = Field(0.05, gt=0, description="largest nu_num fit rms (U) read as nu")

    @model_validator(mode="after")
    def _radii(self):
        if self.r_out <= self.r_in + 2 * self.dx:
            raise ValueError(f"r_out ({self.r_out}) must exceed r_in + 2 dx ({self.r_in + 2 * self.dx})")
        return self


def _rings(radii, dx, rng, jitter):
    xs, ys, rs = [], [], []
    for r in radii:
        n = max(int(round(2 * np.pi * r / dx)), 3)
        phi = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(n) / n
        rr = r + rng.uniform(-jitter, jitter, n) * dx if jitter else np.full(n, r)
        phi = phi + rng.uniform(-jitter, jitter, n) * dx / r if jitter else phi
        xs.append(rr * np.cos(phi))
        ys.append(rr * np.sin(phi))
        rs.append(np.full(n, r))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(rs)


class Annulus(Scene):
    name = "annulus"
    description = "free vortex u = C/r between slip circular walls (paper Figs. 14-15)"
    Params = AnnulusParams
    default_t_end = 1000.0
    default_sample_every = 50.0
    profile_coord = "r"
    paper_figure = "Fig. 15"

    def _dr(self):
        prm = self.params
        n = max(int(round((prm.r_out - prm.r_in) / prm.dx)), 1)
        return n, (prm.r_out - prm.r_in) / n

    def lattice_spacing(self) -> tuple[float, float]:
        return self.params.dx, self._dr()[1]

    def check(self, plugins: dict) -> list[str]:
        """The inner wall's rows (as many as the kernel's radius needs) must fit inside r_in."""
        kernel = plugins.get("kernel")
        if kernel is None:
            return []
        dr = self._dr()[1]
        need = np.ceil(kernel.radius / dr) * dr
        if self.params.r_in >= need:
            return []
        return [f"scene.r_in: {self.params.r_in:g} leaves no room inside for the inner wall that "
                f"kernel {kernel.name!r} (radius {kernel.radius:g}) needs: r_in must be at least "
                f"{need:g}; raise scene.r_in or lower kernel.h"]

    def build(self, kernel, rng):
        prm = self.params
        n, dr = self._dr()
        rows = int(np.ceil(kernel.radius / dr))
        fx, fy, _ = _rings(prm.r_in + (np.arange(n) + 0.5) * dr, prm.dx, rng, prm.jitter)
        ix, iy, _ = _rings(prm.r_in - (np.arange(rows) + 0.5) * dr, prm.dx, rng, 0.0)
        ox, oy, _ = _rings(prm.r_out + (np.arange(rows) + 0.5) * dr, prm.dx, rng, 0.0)
        fluid = Particles.allocate(fx.size)
        fluid.x[:], fluid.y[:] = fx, fy
        walls = Particles.allocate(ix.size + ox.size)
        walls.x[:] = np.concatenate([ix, ox])
        walls.y[:] = np.concatenate([iy, oy])
        walls.kind[:] = WALL
        r = np.hypot(walls.x, walls.y)
        sign = np.where(np.arange(r.size) < ix.size, 1.0, -1.0)  # normals point into the fluid
        walls.nx[:] = sign * walls.x / r
        walls.ny[:] = sign * walls.y / r
        walls.curv[:] = -sign / r  # seen from the fluid: the outer circle concave, the inner convex
        # kernel axes along the wall's tangent: with axes along x an elliptic kernel's wall
        # rows would be thick in one place and thin in another, and the first fluid ring's
        # density would vary around it (13 % at f = 0.6; tests/test_walls.py)
        walls.theta[:] = self.streamline_angle(walls.x, walls.y)
        p = Particles.concat(fluid, walls)
        p.m[:] = prm.dx * dr
        p.rho[:] = 1.0
        nf, ni = fluid.x.size, ix.size
        self.walls = (Wall("inner", slice(nf, nf + ni), False),
                      Wall("outer", slice(nf + ni, len(p)), False))
        R = prm.r_out + (rows + 1) * dr
        return p, nf, Domain((-R, -R), (R, R), (False, False))

    def initial_velocity(self, p, nf):
        x, y = p.x[:nf], p.y[:nf]
        r2 = x * x + y * y
        c = self.params.circulation
        p.vx[:nf] = -c * y / r2
        p.vy[:nf] = c * x / r2

    def predictor(self, st, vx, vy, dt):
        if not self.params.centripetal:
            return
        x, y = st.p.x[: st.nf], st.p.y[: st.nf]
        r = np.hypot(x, y)
        k = -dt * (vx * vx + vy * vy) / (r * r)  # dt * (-|v|^2 / r) along x / r
        vx += k * x
        vy += k * y

    def reference_speed(self) -> float:
        return self.params.circulation / self.params.r_in

    def streamline_angle(self, x, y):
        """Azimuthal: the free vortex's streamlines are the circles about the origin."""
        return np.arctan2(y, x) + 0.5 * np.pi

    def shear_axes(self, x, y):
        """Shear across the rings (radial), flow along them (azimuthal)."""
        r = np.hypot(x, y)
        cr = np.divide(x, r, out=np.ones_like(r), where=r > 0.0)
        sr = np.divide(y, r, out=np.zeros_like(r), where=r > 0.0)
        return cr, sr, -sr, cr

    def planes(self, st, values):
        nf, p = st.nf, st.p
        edges = bin_edges(self.params.r_in, self.params.r_out, self._dr()[1])
        centers, mean, _ = bin_profile(np.hypot(p.x[:nf], p.y[:nf]), values, edges)
        return centers, mean

    def profile(self, st):
        nf, p = st.nf, st.p
        _, ut = azimuthal_velocity(p.x[:nf], p.y[:nf], p.vx[:nf], p.vy[:nf], 0.0, 0.0)
        return self.planes(st, ut)

    def escaped(self, st) -> int:
        """Fluid particles past the first wall-particle ring (half a spacing beyond a wall)."""
        r, half = np.hypot(st.p.x[: st.nf], st.p.y[: st.nf]), 0.5 * self._dr()[1]
        return int(np.count_nonzero((r < self.params.r_in - half) | (r > self.params.r_out + half)))

    def measure(self, run):
        samples = run.samples
        prm = self.params
        r = samples[0][1]
        u_init = prm.circulation / r
        times = np.array([s[0] for s in samples[1:]])
        profiles = np.array([s[2] for s in samples[1:]])
        fit = diffusion.fit_nu(diffusion.annulus, r, u_init, times, profiles, prm.r_in, prm.r_out)
        u_end = samples[-1][2]
        # The 1-D model conserves int u r^2 dr; a torque on the fluid (an anisotropic kernel's
        # non-central pair forces) changes it, and the fit then reads the torque as viscosity.
        ok = np.isfinite(u_end) & np.isfinite(samples[0][2])
        l0, l1 = (np.sum((s[2] * r * r)[ok]) for s in (samples[0], samples[-1]))
        drift = float((l1 - l0) / l0) if l0 else 0.0
        nu_metrics, warnings = diffusion.judged(fit, prm.fit_max_rms, self.reference_speed())
        if abs(drift) > MAX_TORQUE_DRIFT:
            warnings.append(f"nu_num: the profile's angular momentum changed by {100 * drift:.2g} % "
                            f"over the run, which 1-D diffusion cannot do: nu_num also absorbs a "
                            f"torque on the fluid (non-central pair forces)")
        return {
            **nu_metrics,
            "velocity_retention": float(u_end[0] / samples[0][2][0]),
            "profile_angular_momentum_drift": drift,
            "warnings": warnings,
        }
