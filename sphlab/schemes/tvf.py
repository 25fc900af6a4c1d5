"""The transport-velocity formulation (TVF) of Adami, Hu & Adams, JCP 241, 292-307, 2013.

The momentum equation, the transport velocity with its background pressure p_b, the stress
A = rho v (v~ - v) and the kick-drift-kick step are sphlab/schemes/transport.py's. The pressure
is the paper's equation of state (the Tait form with gamma = 1) of the summation density:

    p_a = p0 (rho_a / rho0 - 1),    p0 = rho0 c^2,    c = U / mach,

with U the scene's sound-speed scale (its reference speed unless it says otherwise), rho0 the summation density of the scene's ideal lattice, so a relaxed lattice is at
p = 0. A wall particle's pressure is that of its own summation density (wall_model.
wall_density: summation) or the fluid particle's (mirror), as in wcsph.

The pressure is a function of the particles' positions, so a scene's initial pressure field
(Scene.initial_pressure, e.g. the Taylor-Green vortex's) cannot be imposed: the run starts from
the relaxed lattice's own pressure and builds the flow's pressure in an acoustic start-up
(which is why TVF loses amplitude early in the Taylor-Green vortex; docs/results.md).

Time-step bounds: transport.py's (CFL 0.25 h / (c + U), viscous 0.125 h^2 / nu, force bound).
"""

from __future__ import annotations

import numba as nb

from .transport import TransportParams, TransportVelocityScheme


@nb.njit(cache=True)
def tvf_pressure(rho, rho0, p0, n, pr):
    """p = p0 (rho / rho0 - 1) for the particles a < n."""
    for a in range(n):
        pr[a] = p0 * (rho[a] / rho0 - 1.0)


class TVFParams(TransportParams):
    # conservative (Adami et al. 2013's own): the advective form keeps tvf's uniform channel
    # (unstable at t = 150 with it at dt = 0.02) but drags its parabolic channel (mean velocity
    # -22 % by t = 2400, against a diffusive profile with nu_num 0.072): docs/results.md.
    # dt: 0.02 (TransportParams) except in a uniform flow past resting slip walls, where Adami's
    # stress feeds the walls' O(U dt) velocity noise: 0.01 there (studies/paper.yaml's
    # uniform_tvf; docs/decisions.md, "tvf's time step in a uniform flow").
    pass


class TVF(TransportVelocityScheme):
    name = "tvf"
    description = ("transport-velocity formulation (Adami, Hu & Adams 2013): EOS pressure of the "
                   "summation density, background pressure, KDK")
    Params = TVFParams

    def describe(self, st) -> dict:
        return {**super().describe(st), "initial_pressure": "equilibrium"}

    def _pressure(self, st, at_rest: bool) -> None:
        n = len(st.p) if st.wall_model.own_density else st.nf
        p0 = self.rho0 * self.c * self.c
        tvf_pressure(st.p.rho, self.rho0, p0, n, self.work["pr"])
        # pavg stays 0: TVF has no average-pressure subtraction
