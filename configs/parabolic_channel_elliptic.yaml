# Inviscid parabolic flow between slip plates, paper Sec. 3.2, Figs. 9-10, with the elliptic
# M4 kernel of f = 0.5 (the paper's Fig. 10). The flow runs along x: major axes fixed along x.
scene:
  name: parabolic_channel
scheme:
  name: density_homogenization
  dt: 0.05
  iterations: 4
  bound_fraction: 0.22   # C at 0.22 of its linear stability bound (C dt = 0.39 for M4, N = 4)
kernel:
  name: elliptic
  f: 0.5
wall_model:
  name: normal_only
viscosity:
  name: none
orientation:
  name: fixed
  angle_deg: 0
