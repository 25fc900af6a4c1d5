# The Taylor-Green vortex in a doubly periodic box, no walls: the standard SPH viscosity test
# (PySPH and JAX-SPH ship it). L = 50 particle spacings, U = 1, nu = 0.5: Re = U L / nu = 100,
# PySPH's setting, at 50 particles per side; t = 250 is five eddy turnovers L / U.
# nu_eff / nu from the decay rate of the velocity amplitude after the first turnover.
# dt = 0.1: the explicit viscous term needs nu dt / h^2 <= 0.125 (0.05 here).
scene:
  name: taylor_green
scheme:
  name: density_homogenization
  dt: 0.1
  iterations: 4
  bound_fraction: 0.22   # C at 0.22 of its linear stability bound (C dt = 0.39 for M4, N = 4)
kernel:
  name: m4
viscosity:
  name: morris
  nu: 0.5
run:
  monitor:
    # The profile is a projection on the mode; while a square lattice reorganises under the
    # first strain (t ~ 3-6) its bin-to-bin noise reaches 0.05-0.1 U in every scheme, and the
    # runs then decay smoothly. The channels' 0.05 would end them there; noise_final and the
    # decay fit's residual say whether a run stays noisy.
    max_noise: 0.15
