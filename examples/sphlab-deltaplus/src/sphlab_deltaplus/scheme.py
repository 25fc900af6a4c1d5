"""delta-plus SPH (Sun, Colagrossi, Marrone & Zhang 2017, CMAME 315, 25-49) as a sphlab scheme.

delta-plus SPH is weakly compressible SPH with delta-SPH density diffusion and a particle
shifting technique. Here it is sphlab's WCSPH (:mod:`sphlab.schemes.wcsph`: kick-drift-kick,
continuity density with delta-SPH diffusion, delta = 0.1) with the paper's linear equation of
state p = c^2 (rho - rho0), and the shift applied after each drift, before the forces at the
shifted positions (:meth:`WCSPH.after_drift`):

    dr_a = -CFL Ma (2h)^2 sum_b [1 + R (W_ab / W(dx))^n] V_b grad_a W_ab,   R = 0.2, n = 4,

with CFL = c dt / h, Ma = U / c (so CFL Ma = U dt / h), 2h the kernel's support radius (support
x h, h the kernel's mean axis scale) and V_b = m_b / rho_b; the loop is
:func:`sphlab_deltaplus.shift_loops.shift_pass`. Positions only, as in the paper: velocity and
density are not corrected for the shift (the later "consistent" delta-plus adds those terms).

Where this differs from the paper, and why:

- kick-drift-kick, not fourth-order Runge-Kutta: sphlab's WCSPH integrator, so that at equal dt
  the shift (and the EOS) is all that differs from the ``wcsph`` scheme;
- Molteni & Colagrossi's diffusion term, not Antuono's renormalised one, which corrects the
  hydrostatic density gradient: sphlab's flows have no gravity;
- no tensile-instability control (the pressure term's p_b - p_a where p_a < 0), which would
  need a pressure loop of its own, and no free-surface treatment (sphlab's flows have none).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from sphlab.schemes.wcsph import WCSPH, WCSPHParams
from sphlab.space import wrap
from sphlab.specialize import passes_for, plugin_functions

TEMPLATE = Path(__file__).with_name("shift_loops.py")


class DeltaPlusParams(WCSPHParams):
    # The paper's state equation; tait gives WCSPH's, for a comparison with the shift alone.
    eos: Literal["tait", "linear"] = Field("linear", description="equation of state")
    # A multiple of the paper's coefficient CFL Ma (2h)^2; 0 turns the shift off (wcsph).
    shift: float = Field(1.0, ge=0, le=4, description="shift / the paper's CFL Ma (2h)^2")
    # The anti-clustering term's weight and exponent: the paper's R = 0.2, n = 4.
    shift_r: float = Field(0.2, ge=0, le=1, description="anti-clustering weight R")
    shift_n: int = Field(4, ge=1, le=8, description="anti-clustering exponent n")


class DeltaPlus(WCSPH):
    name = "deltaplus"
    description = "delta-plus SPH: WCSPH, delta-SPH diffusion and particle shifting (Sun 2017)"
    Params = DeltaPlusParams

    def prepare(self, st) -> None:
        super().prepare(st)
        prm, k = self.params, st.kernel
        self.loops = passes_for(TEMPLATE, **plugin_functions(k, st.wall_model, st.viscosity))
        h, U = self.h_mean, st.scene.reference_speed()
        cfl_ma = U * prm.dt / h  # CFL Ma = (c dt / h)(U / c), whatever sets c
        self.coef = prm.shift * cfl_ma * (k.support * h) ** 2
        dx = math.sqrt(math.prod(st.scene.lattice_spacing()))
        self.w_dx = k.sigma * k.shape(dx / h) / (h * h)  # W at one lattice spacing
        self.dx = dx
        self.shift_xy = np.zeros((2, st.nf))
        self.largest_shift = 0.0

    def after_drift(self, st, at_rest: bool) -> None:
        """Shift the fluid particles (the relaxation's steps too: it settles the lattice)."""
        if self.coef == 0.0:
            return
        p, nf, prm, (sx, sy) = st.p, st.nf, self.params, self.shift_xy
        st.neighbors_at(p.x, p.y)
        self.loops.shift_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho, nf,
                              st.wall_model.own_density, self.coef, prm.shift_r,
                              float(prm.shift_n), self.w_dx, sx, sy)
        p.x[:nf] += sx
        p.y[:nf] += sy
        wrap(p.x, p.y, st.origin, st.period)
        if nf and not at_rest:
            self.largest_shift = max(self.largest_shift, float(np.max(np.hypot(sx, sy))))

    def describe(self, st) -> dict:
        """``shift_coefficient``: CFL Ma (2h)^2 times ``shift``, as this run resolved it."""
        return {"shift_coefficient": self.coef}

    def summary(self, st) -> dict:
        """``shift_max_dx``: the largest shift of one step after t = 0, in lattice spacings."""
        return {"shift_max_dx": self.largest_shift / self.dx}
