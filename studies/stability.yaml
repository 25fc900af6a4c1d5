# Where each method breaks: the time step dt, the corrector strength C and the number of
# corrector iterations N, in the Rayleigh flow (the paper's viscous case, where it reports noise
# and instability above f = 0.7) over the paper's duration (t = 250).
#
#   sphlab study studies/stability.yaml --out results/stability
#
# 94 runs: 40 of the circular kernel and 54 of the elliptic one (a circular run costs ~1 s at
# dt = 0.25, an elliptic one 2-5 s; smaller dt and larger N cost proportionally more, unstable
# runs stop early). 1.5 minutes on 2 cores (0.2.0); results in docs/stability/
# The stability monitor (run.monitor) ends a run that blows up, turns noisy or loses particles
# through a wall: status 'unstable', with the reason, in results.csv and report.md.
name: stability
description: >
  Stability of density homogenisation in the Rayleigh flow: dt against C (N = 4), and N against C
  (dt = 0.25), with the circular M4 kernel; the f axis with the elliptic kernel below.

base: configs/rayleigh.yaml
set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: dt_C
    grid:
      scheme.dt: [0.1, 0.25, 0.5, 1.0]
      scheme.correction: [0.4, 0.8, 1.6, 3.2, 6.4]

  - name: N_C
    grid:
      scheme.iterations: [1, 2, 4, 8]
      scheme.correction: [0.4, 0.8, 1.6, 3.2, 6.4]

  # f against dt, and f against C, axes fixed along the flow (the Rayleigh flow runs along x).
  - name: f_dt
    set:
      kernel.name: elliptic
      viscosity: {name: transformed, nu: 0.15}
    grid:
      kernel.f: [0.0, 0.2, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85]
      scheme.dt: [0.1, 0.25, 0.5]
  
  - name: f_C
    set:
      kernel.name: elliptic
      viscosity: {name: transformed, nu: 0.15}
    grid:
      kernel.f: [0.0, 0.2, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85]
      scheme.correction: [0.8, 1.6, 3.2]

metrics: [nu_eff_ratio, nu_delta_ratio, noise_final, density_error_final, psi6_final]
figures:
  nu_eff_vs_f: {x: kernel.f}
  stability_map:
    - {x: scheme.correction, y: scheme.dt}
    - {x: scheme.correction, y: scheme.iterations}
    - {x: kernel.f, y: scheme.dt}
    - {x: kernel.f, y: scheme.correction}
  speed_accuracy: {}
