# Free vortex in a concentric annulus, paper Sec. 3.4, Figs. 14-15: circular M4 kernel.
scene:
  name: annulus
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
  name: none
