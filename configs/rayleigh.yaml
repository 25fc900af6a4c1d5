# Rayleigh flow (Stokes' first problem), paper Sec. 3.3, Figs. 11-13: circular M4 kernel.
scene:
  name: rayleigh
scheme:
  name: density_homogenization
  dt: 0.25
  iterations: 4
  correction: 1.6
kernel:
  name: m4
wall_model:
  name: normal_only
viscosity:
  name: morris
  nu: 0.15
run:
  t_end: 250
