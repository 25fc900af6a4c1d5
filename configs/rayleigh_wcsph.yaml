# Rayleigh flow (Stokes' first problem), paper Sec. 3.3, with weakly compressible SPH as the
# baseline scheme: circular M4 kernel, the paper's nu = 0.15 and duration t = 250.
# dt = 0.02 is under the CFL bound 0.25 h / (c + U) = 0.0227 at mach 0.1 (c = 10 U); delta-SPH
# density diffusion is on (0.1) with the continuity density, off with density: summation.
scene:
  name: rayleigh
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
  name: morris
  nu: 0.15
run:
  t_end: 250
