# Free vortex in a concentric annulus, paper Sec. 3.4, Figs. 14-15, with the elliptic M4 kernel
# of f = 0.6. The major axes follow the local mean flow (the paper's choice); the analytic
# azimuthal direction, an upper bound: --set orientation.name=scene
scene:
  name: annulus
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
  name: none
orientation:
  name: mean_flow
