# Rayleigh flow (Stokes' first problem), paper Sec. 3.3, with EDAC and the transport velocity
# (Ramachandran & Puri 2019): circular M4 kernel, the paper's nu = 0.15 and duration t = 250.
# dt = 0.02 is under the CFL bound 0.25 h / (c + U) = 0.0227 at mach 0.1 (c = 10 U); EDAC's
# pressure-diffusion bound 0.125 h^2 / nu_e = h / (alpha c) = 0.05 at alpha = 2 (sphlab's
# default; the paper recommends 0.5: sphlab/schemes/edac.py) does not bind.
# Background pressure rho0 c^2 (the paper's internal-flow choice; it rearranges the sheared
# layer's rows: nu_flux 0.947 against the operator's moment 0.984, where 0.5 reads 0.974 against
# 0.986 but lets the parabolic channel's density run away: sphlab/schemes/edac.py); walls as
# the paper's normal-only ones, whose particles carry the Shepard-extrapolated fluid pressure.
scene:
  name: rayleigh
scheme:
  name: edac
  dt: 0.02
  mach: 0.1
  alpha: 2.0
  background: 1.0
kernel:
  name: m4
wall_model:
  name: normal_only
viscosity:
  name: morris
  nu: 0.15
run:
  t_end: 250
