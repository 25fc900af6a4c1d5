# The Taylor-Green vortex (configs/taylor_green.yaml) with weakly compressible SPH as the
# baseline scheme: circular M4 kernel, Re = 100. dt = 0.02 is under the CFL bound
# 0.25 h / (c + U) = 0.0227 at mach 0.1. The density starts uniform at rest and the run starts
# without the exact pressure field, so an acoustic start-up comes with it.
scene:
  name: taylor_green
scheme:
  name: wcsph
  dt: 0.02
  mach: 0.1
  eos: tait
  density: continuity
kernel:
  name: m4
viscosity:
  name: morris
  nu: 0.5
