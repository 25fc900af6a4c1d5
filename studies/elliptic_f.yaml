# Numerical viscosity of the inviscid channel and annulus against the flattening f, for each
# orientation strategy, at the paper's durations (issue 4; the Rayleigh f sweep is in paper.yaml).
#
#   sphlab study studies/elliptic_f.yaml --out results/elliptic_f
#
# 28 runs, 6 minutes on 2 cores with sphlab 0.2.0 (a parabolic run of 48 000 steps costs
# 25-110 s); docs/elliptic_f/
name: elliptic_f
description: >
  nu_num of the inviscid parabolic channel (t = 2400) and of the free vortex in the annulus
  (t = 1000) against the flattening f of the elliptic kernel, per orientation strategy.

set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: parabolic_f
    base: configs/parabolic_channel_elliptic.yaml
    grid:
      kernel.f: [0.2, 0.4, 0.6]
      orientation.name: [fixed, velocity, mean_flow, shear]

  - name: annulus_f
    base: configs/annulus_elliptic.yaml
    grid:
      kernel.f: [0.2, 0.4, 0.6, 0.7]
      orientation.name: [velocity, mean_flow, scene, shear]

metrics: [nu_num, velocity_retention, angular_momentum_rel_drift, psi6_final]
figures:
  nu_eff_vs_f: {x: kernel.f, metric: nu_num}
  stability_map: {x: kernel.f, y: orientation.name}
  profiles: {}
