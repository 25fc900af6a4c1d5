# Rayleigh flow (Stokes' first problem), paper Sec. 3.3, Figs. 11-13, with the elliptic M4
# kernel of f = 0.6 (the paper's choice, effective viscosity ~0.98 nu) and the transformed
# viscosity (Eq. 8-9). The flow runs along x everywhere: major axes fixed along x.
scene:
  name: rayleigh
scheme:
  name: density_homogenization
  dt: 0.25
  iterations: 4
  bound_fraction: 0.22   # C at 0.22 of its linear stability bound (C dt = 0.39 for M4, N = 4)
kernel:
  name: elliptic
  f: 0.6
wall_model:
  name: normal_only
viscosity:
  name: transformed
  nu: 0.15
orientation:
  name: fixed
  angle_deg: 0
run:
  t_end: 250
