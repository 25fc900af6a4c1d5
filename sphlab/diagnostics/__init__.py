"""Analysis functions, independent of the scheme engine: profiles, fits, references, order.

* :mod:`.profiles`: binned means (x-averaged u(y), azimuthal u_theta(r)).
* :mod:`.fits`: Rayleigh-flow effective viscosity (erfc least squares, the paper's delta(0.01 U)).
* :mod:`.diffusion`: exact 1-D viscous references for the inviscid cases and the fit of nu_num.
* :mod:`.order`: bond-orientational order |psi_6| (crystallisation).
"""

from .diffusion import annulus, annulus_cells, channel, fit_nu
from .fits import delta_thickness, erfc_profile, fit_erfc, nu_from_delta
from .order import mean_psi6, psi6
from .profiles import azimuthal_velocity, bin_edges, bin_profile

__all__ = [
    "annulus", "annulus_cells", "azimuthal_velocity", "bin_edges", "bin_profile", "channel",
    "delta_thickness", "erfc_profile", "fit_erfc", "fit_nu", "mean_psi6", "nu_from_delta",
    "psi6",
]
