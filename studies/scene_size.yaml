# Model no more than a scene needs: the smallest periodic strip and annulus that give the same
# result. Each scene size is run over three seeds of the initial jitter, so that a size effect
# can be told from run-to-run noise.
#
#   sphlab study studies/scene_size.yaml --out results/scene_size
#
# 51 points (48 distinct runs): 2 minutes on 2 cores (the largest scenes dominate); docs/scene_size/
# The periodic length must hold the kernel support and the neighbour skin twice (>= 4.6 for M4).
name: scene_size
description: >
  Scene-size independence: the periodic length of the channels (Rayleigh flow: nu_eff / nu;
  parabolic flow: nu_num), the channel height above the Rayleigh boundary layer, and the outer
  radius of the annulus (nu_num), each over three seeds.

seeds: [0, 1, 2]
set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: rayleigh_length
    base: configs/rayleigh.yaml
    grid:
      scene.length: [5, 6, 8, 10, 20, 40]

  # The boundary layer is 3.64 sqrt(nu t) = 22.3 thick at t = 250: the slip lid must stay above it.
  - name: rayleigh_height
    base: configs/rayleigh.yaml
    grid:
      scene.height: [25, 30, 37.68, 50]

  # A quarter of the paper's duration: nu_num is fitted over the whole run, whatever its length.
  - name: parabolic_length
    base: configs/parabolic_channel.yaml
    set:
      run.t_end: 600
    grid:
      scene.length: [5, 10, 20, 40]

  - name: annulus_r_out
    base: configs/annulus.yaml
    grid:
      scene.r_out: [34, 40, 50]

metrics: [nu_eff_ratio, nu_delta_ratio, nu_num, velocity_retention, n_particles]
figures:
  nu_eff_vs_f: {x: scene.length, missing_x: 20, cases: [rayleigh_length, rayleigh_height]}
  speed_accuracy: {cost: loop_time_s, metric: nu_eff_ratio, target: 1.0}
  stability_map: {x: scene.length, y: scene.height, missing: 0}
