# Inviscid parabolic flow between slip plates, paper Sec. 3.2, with weakly compressible SPH as
# the baseline scheme: circular M4 kernel, duration t = 2400. dt = 0.02 is under the CFL bound
# 0.25 h / (c + U) = 0.0225 at mach 0.1 (c = 10 U_max).
scene:
  name: parabolic_channel
scheme:
  name: wcsph
  dt: 0.02
  mach: 0.1
  eos: tait
  density: continuity
kernel:
  name: m4
wall_model:
  name: normal_only
viscosity:
  name: none
