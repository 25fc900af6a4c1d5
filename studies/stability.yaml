# Where each method breaks: the time step dt, the corrector strength (as a fraction of its
# linear stability bound, sphlab/schemes/corrector_stability.py) and the number of corrector
# iterations N, in the Rayleigh flow over the paper's duration (t = 250).
#
#   sphlab study studies/stability.yaml --out results/stability
#
# 102 runs; a circular run costs 5-10 s at dt = 0.25 on this project's 2-core machine, an
# elliptic one 20-60 s, unstable runs stop early; docs/stability/ and docs/results.md.
# The linear analysis predicts: stable below bound_fraction 1 for every dt and N (the bound is
# on C dt, and for odd N it is lower, 4/3 instead of 2 for N = 1, which the fraction includes).
# The stability monitor (run.monitor) ends a run that blows up, turns noisy or loses particles
# through a wall: status 'unstable', with the reason, in results.csv and report.md.
name: stability
description: >
  Stability of density homogenisation in the Rayleigh flow: dt against the corrector strength
  as a fraction of its linear stability bound (N = 4), and N against that fraction (dt = 0.25),
  with the circular M4 kernel; the flattening f against dt and against the fraction with the
  elliptic kernel, axes along the flow.

base: configs/rayleigh.yaml
set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: dt_fraction
    grid:
      scheme.dt: [0.1, 0.25, 0.5, 1.0]
      scheme.bound_fraction: [0.22, 0.5, 0.8, 0.95, 1.1, 1.5]

  - name: N_fraction
    grid:
      scheme.iterations: [1, 2, 3, 4, 8]
      scheme.bound_fraction: [0.22, 0.5, 0.8, 0.95, 1.1, 1.5]

  # f against dt, and f against the fraction, axes fixed along the flow (along x).
  - name: f_dt
    set:
      kernel.name: elliptic
      viscosity: {name: transformed, nu: 0.15}
    grid:
      kernel.f: [0.0, 0.2, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8]
      scheme.dt: [0.1, 0.25, 0.5]

  - name: f_fraction
    set:
      kernel.name: elliptic
      viscosity: {name: transformed, nu: 0.15}
    grid:
      kernel.f: [0.0, 0.2, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8]
      scheme.bound_fraction: [0.22, 0.5, 0.8]

metrics: [nu_eff_ratio, nu_flux_ratio, nu_delta_ratio, corrector_mach, noise_final,
          density_error_final, psi6_final]
figures:
  # nu_eff against f from the f sweeps only (the circular dt and N sweeps are in the maps)
  nu_eff_vs_f: {x: kernel.f, cases: [f_dt, f_fraction]}
  stability_map:
    - {x: scheme.bound_fraction, y: scheme.dt}
    - {x: scheme.bound_fraction, y: scheme.iterations}
    - {x: kernel.f, y: scheme.dt}
    - {x: kernel.f, y: scheme.bound_fraction}
  speed_accuracy: {}
