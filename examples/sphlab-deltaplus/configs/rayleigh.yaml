# The Rayleigh flow (Stokes' first problem, the paper's Sec. 3.3: nu = 0.15, t = 250) with
# delta-plus SPH: configs/rayleigh_wcsph.yaml of sphlab with the shift and the linear EOS, at
# the same dt = 0.02 (under the CFL bound 0.25 h / (c + U) = 0.0227 at mach 0.1).
scene:
  name: rayleigh
scheme:
  name: deltaplus
  dt: 0.02
  mach: 0.1
  eos: linear
  density: continuity
  shift: 1.0
kernel:
  name: m4
wall_model:
  name: normal_only
viscosity:
  name: morris
  nu: 0.15
run:
  t_end: 250
