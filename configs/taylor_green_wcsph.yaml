# The Taylor-Green vortex (configs/taylor_green.yaml) with weakly compressible SPH as the
# baseline scheme: circular M4 kernel, Re = 100. dt = 0.02 is under the CFL bound
# 0.25 h / (c + U) = 0.0227 at mach 0.1. The density starts uniform at rest and the run starts
# without the exact pressure field, so an acoustic start-up comes with it.
scene:
  name: taylor_green
  # The glass start's displacement: at the default 0.45 the closest pairs put the first
  # relaxation step's acceleration above the force bound (dt = 0.02 needs |a| < 156; 175-343
  # measured at 0.35-0.45, seed 0); 0.3 stays under it (seeds 0-2).
  glass_jitter: 0.3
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
run:
  monitor:
    # The profile is a projection on the mode; while a square lattice reorganises under the
    # first strain (t ~ 3-6) its bin-to-bin noise reaches 0.05-0.1 U in every scheme, and the
    # runs then decay smoothly. The channels' 0.05 would end them there; noise_final and the
    # decay fit's residual say whether a run stays noisy.
    max_noise: 0.15
