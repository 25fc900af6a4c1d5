"""Conservation and the density: what every run records at every sample.

Mass is conserved by construction (fixed particle masses). Linear momentum is conserved to
round-off by the antisymmetric pair forces in a periodic box (tests/test_scheme_physics.py);
walls and scene terms exchange momentum with the fluid, so the drift is the walls' work.
Angular momentum is conserved by central pair forces only: the elliptic kernel's corrector
is not central, which is what ``angular_momentum_rel_drift`` shows in the annulus.
"""

from __future__ import annotations

import numpy as np

from .sampled import Diagnostic


class Conservation(Diagnostic):
    name = "conservation"
    description = "mean velocity, kinetic energy, linear and angular momentum, density error"

    def sample(self, st, scheme) -> dict:
        p, nf, rho0 = st.p, st.nf, scheme.rho0
        vx, vy, m = p.vx[:nf], p.vy[:nf], p.m[:nf]
        return {
            "mean_u": float(np.mean(vx)),
            "kinetic_energy": float(0.5 * np.sum(m * (vx * vx + vy * vy))),
            "momentum_x": float(np.sum(m * vx)), "momentum_y": float(np.sum(m * vy)),
            "angular_momentum": float(np.sum(m * (p.x[:nf] * vy - p.y[:nf] * vx))),
            "density_error": float(np.mean(np.abs(p.rho[:nf] - rho0)) / rho0),
            "density_error_max": float(np.max(np.abs(p.rho[:nf] - rho0)) / rho0),
            "max_speed": float(np.sqrt(np.max(vx * vx + vy * vy))),
        }

    def summary(self, rows, st) -> dict:
        first, last = rows[0], rows[-1]
        out = {"density_error_final": last["density_error"],
               "momentum_x_drift": last["momentum_x"] - first["momentum_x"]}
        if first["kinetic_energy"] > 0:  # a flow that starts at rest has no L(0) to compare with
            l0 = first["angular_momentum"]
            out["angular_momentum_rel_drift"] = (last["angular_momentum"] - l0) / abs(l0) if l0 \
                else None
        return out
