"""The viscous operator's own zero: its discrete second moment on the run's particles.

A viscosity operator L_h is consistent when, applied to a field whose Laplacian is known, it
returns that Laplacian. On particles it does so only approximately, and a scheme measured
against nu inherits the operator's bias as "numerical viscosity". This diagnostic measures
the bias on the particles the run actually has, at every sample:

    M_a = e . L_h[q_a](r_a) / nu,   q_a(r) = ((r - r_a) . s)^2 / 2 e,   Laplacian q_a = e,

with s the flow's shear direction and e its flow direction (``Scene.shear_axes``), the same
pairs, densities and wall partners as the operator's pass (``moment_pass`` in
sphlab/schemes/viscous_passes.py), averaged over the fluid clear of slip walls
(``clear_of_slip_walls``).
A periodic box has no quadratic; there the operator is applied to the scene's own mode
(``Scene.viscous_mode``: a field u with exact Laplacian lap u) and

    M = sum_a u_a . L_h[u]_a / (nu sum_a u_a . lap u_a),

the moment the decay rate of that mode sees. M = 1 for an exact operator; a scheme that adds
no viscosity of its own reads nu_eff = M nu, so ``nu_scheme_excess = nu_eff - M nu`` is the
scheme's numerical viscosity apart from the operator's (one per estimator, ``annotate``).
"""

from __future__ import annotations

import re

import numpy as np

from .sampled import Diagnostic

# every nu_eff - nu a scene reports (nu_excess, nu_flux_excess, nu_excess_fixed_offset, ...)
EXCESS = re.compile(r"^nu_[a-z_]*excess[a-z_]*$")


def particle_moments(st) -> np.ndarray:
    """M_a at each fluid particle, from the quadratic along the scene's shear axes."""
    p = st.p
    sx, sy, ex, ey = (np.ascontiguousarray(v, dtype=float) for v in st.scene.shear_axes(p.x, p.y))
    return st.engine.operator_moment(sx, sy, ex, ey)


def mode_moment(st, mode) -> float:
    """M of the operator on a whole-scene field (vx, vy) with exact Laplacian (lx, ly)."""
    vx, vy, lx, ly = (np.ascontiguousarray(v, dtype=float) for v in mode)
    nf = st.nf
    ax, ay = np.zeros(nf), np.zeros(nf)
    st.engine.viscous_acceleration(vx, vy, ax, ay)
    exact = np.sum(vx[:nf] * lx[:nf] + vy[:nf] * ly[:nf])
    return float(np.sum(vx[:nf] * ax + vy[:nf] * ay) / (st.viscosity.nu * exact))


def clear_of_slip_walls(st) -> np.ndarray:
    """Fluid particles with no slip-wall particle among their neighbours. A slip wall carries
    no shear stress, so the operator there has half a support by design (M_a ~ 0.5): that is
    the wall's boundary condition, which no shear flow beside it tests, not the interior zero."""
    table, counts, first = st.nl.rows
    nf = st.nf
    cols = np.arange(table.shape[1])
    wall = (cols >= first[:nf, None]) & (cols < counts[:nf, None])
    partner = np.where(wall, table[:nf], 0)  # entries past a row's count are not particles
    slip = wall & (st.p.noslip[partner] == 0)
    return ~slip.any(axis=1)


def moment(st) -> float:
    """The fluid's M: along the scene's mode where it has one, else the mean of M_a over the
    fluid clear of slip walls (over all of it if none is)."""
    mode = st.scene.viscous_mode(st)
    if mode is not None:
        return mode_moment(st, mode)
    m, clear = particle_moments(st), clear_of_slip_walls(st)
    return float(np.mean(m[clear] if clear.any() else m))


class OperatorMoment(Diagnostic):
    name = "operator_moment"
    description = "the viscous operator's second moment on the run's particles (its zero)"

    def sample(self, st, scheme) -> dict:
        if not st.viscosity.active or st.nf == 0:
            return {}  # an inviscid run has no operator to measure
        return {"operator_moment": moment(st)}

    def summary(self, rows, st) -> dict:
        series = [r["operator_moment"] for r in rows if "operator_moment" in r]
        if not series:
            return {}
        out = {"operator_moment": float(np.mean(series)), "operator_moment_initial": series[0],
               "operator_moment_final": series[-1]}
        values = particle_moments(st) if st.scene.viscous_mode(st) is None else None
        # the final state of a run the monitor stopped may not be finite: no planes then
        planes = st.scene.planes(st, values) if values is not None and np.isfinite(
            values).all() else None
        if planes is not None:
            out["operator_moment_planes"] = [round(float(v), 5) if np.isfinite(v) else None
                                             for v in planes[1]]
        return out

    def annotate(self, metrics, st) -> dict:
        """nu_scheme_excess for each estimator's excess: nu_eff - M nu = excess + (1 - M) nu,
        with M the run's mean operator_moment."""
        m, nu = metrics.get("operator_moment"), st.viscosity.nu
        if m is None or not nu > 0:
            return {}
        return {k.replace("excess", "scheme_excess", 1): (v + (1.0 - m) * nu
                                                          if isinstance(v, float) else None)
                for k, v in metrics.items() if EXCESS.match(k) and "scheme" not in k}
