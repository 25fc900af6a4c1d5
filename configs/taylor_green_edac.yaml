# The Taylor-Green vortex (configs/taylor_green.yaml: L = 50 spacings, U = 1, nu = 0.5,
# Re = U L / nu = 100, 50 x 50 particles) with EDAC and the transport velocity (Ramachandran &
# Puri 2019): circular M4 kernel at h = spacing, c = 10 U, alpha = 2 (sphlab's default),
# background pressure rho0 c^2 (0.987 of the exact decay; 0.990 at 0.5, 0.997 at 0.25:
# sphlab/schemes/edac.py). dt = 0.02 is under the CFL bound 0.25 h / (c + U) = 0.0227 (the
# viscous bound is 0.25, EDAC's h / (alpha c) = 0.05). The run starts from the scene's exact
# initial pressure, added at the first step after the relaxation at rest.
scene:
  name: taylor_green
scheme:
  name: edac
  dt: 0.02
  mach: 0.1
  alpha: 2.0
  background: 1.0
kernel:
  name: m4
viscosity:
  name: morris
  nu: 0.5
run:
  monitor:
    # As configs/taylor_green.yaml: the projection's bin-to-bin noise while the square
    # lattice reorganises under the first strain (t ~ 3-6) reaches 0.05-0.1 U.
    max_noise: 0.15
