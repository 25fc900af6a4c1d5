# Inviscid parabolic flow between slip plates, paper Sec. 3.2, Figs. 9-10: circular M4 kernel.
scene:
  name: parabolic_channel
scheme:
  name: density_homogenization
  dt: 0.05
  iterations: 4
  bound_fraction: 0.22   # C at 0.22 of its linear stability bound (C dt = 0.39 for M4, N = 4)
kernel:
  name: m4
wall_model:
  name: normal_only
viscosity:
  name: none
