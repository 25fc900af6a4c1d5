# Stability as a probability: the three paper-study runs whose status flipped between builds
# that differ only in round-off (docs/results.md, "marginal"), over five seeds of the initial
# jitter. A seed changes the start by up to 0.05 spacings; if the status then varies too, the
# configuration sits at the edge of stability and a single run says little.
#
#   sphlab study studies/marginal.yaml --out results/marginal
#
# 15 runs, 7 minutes on 2 cores (806 s of runs); docs/marginal/
name: marginal
description: >
  The elliptic kernel at h = 1.3 spacings in the parabolic channel (f = 0.5, fixed axes) and in
  the annulus (f = 0.6, mean-flow and analytic axes), at the paper's durations, over five seeds:
  how often each ends unstable, and the spread of nu_num where it does not.

seeds: [0, 1, 2, 3, 4]
set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: parabolic_elliptic_h13
    base: configs/parabolic_channel_elliptic.yaml
    set:
      kernel.h: 1.3
  - name: annulus_elliptic_h13
    base: configs/annulus_elliptic.yaml
    set:
      kernel.h: 1.3
    grid:
      orientation.name: [mean_flow, scene]

metrics: [nu_num, velocity_retention, angular_momentum_rel_drift]
figures:
  stability_map: {x: seed, y: orientation.name}
