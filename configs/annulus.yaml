# Free vortex in a concentric annulus, paper Sec. 3.4, Figs. 14-15: circular M4 kernel.
scene:
  name: annulus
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
  name: none
