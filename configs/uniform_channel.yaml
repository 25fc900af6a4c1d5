# Inviscid uniform flow between slip plates, paper Sec. 3.1, Figs. 7-8, with the paper's
# normal-only walls. The conventional walls: --set wall_model.name=full
scene:
  name: uniform_channel
scheme:
  name: density_homogenization
  dt: 0.05
  iterations: 4
  correction: 8.0
kernel:
  name: m4
wall_model:
  name: normal_only
viscosity:
  name: none
