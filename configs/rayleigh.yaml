# Rayleigh flow (Stokes' first problem), paper Sec. 3.3, Figs. 11-13: circular M4 kernel.
scene:
  name: rayleigh
scheme:
  name: density_homogenization
  dt: 0.25
  iterations: 4
  bound_fraction: 0.22   # C at 0.22 of its linear stability bound (C dt = 0.39 for M4, N = 4)
kernel:
  name: m4
wall_model:
  name: normal_only
viscosity:
  name: morris
  nu: 0.15
run:
  t_end: 250
