# The Taylor-Green vortex (L = 50, nu = 0.5: Re = 100) with delta-plus SPH: sphlab's
# configs/taylor_green_wcsph.yaml with the shift and the linear EOS, at the same dt = 0.02
# (under the CFL bound 0.0227 at mach 0.1) and the same glass start (jitter 0.3, seed 0).
scene:
  name: taylor_green
  glass_jitter: 0.3
scheme:
  name: deltaplus
  dt: 0.02
  mach: 0.1
  eos: linear
  density: continuity
  shift: 1.0
kernel:
  name: m4
viscosity:
  name: morris
  nu: 0.5
run:
  monitor:
    # as sphlab's: the square lattice's reorganisation at t ~ 3-6 is noisy in every scheme
    max_noise: 0.15
