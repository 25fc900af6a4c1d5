# Orientation strategies side by side on the four flows of issue 14, item 2, at shortened
# durations for the channel and the annulus (t = 400: the ranking of studies/elliptic_f.yaml at
# its full durations is already clear there): does the flow-agnostic `adaptive` strategy come
# within 20 % of the best strategy's nu_num in the channel and the annulus, and within 2 % of
# the best nu_eff in the Rayleigh flow? `adaptive_06` is the strategy as sphlab 0.6 shipped it
# (no turn with the streamline, the global rest speed only), for the before/after; the
# `_seeds` cases repeat the deciding pairs on two more seeds of the initial jitter, and
# `rayleigh_f06_h13` is the Rayleigh flow at the paper's best h (seeds 0-2).
#
#   sphlab study studies/flow_agnostic.yaml --out results/flow_agnostic
#
# 43 runs; docs/flow_agnostic/
name: flow_agnostic
description: >
  nu_num of the inviscid parabolic channel (f = 0.4) and annulus (f = 0.6) at t = 400, and
  nu_eff / nu of the Rayleigh flow (f = 0.6, h = spacing and 1.3, t = 250) and of the
  Taylor-Green vortex (f = 0.4), per orientation strategy, the flow-agnostic adaptive one
  included (and as sphlab 0.6 shipped it, adaptive_06).

set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: parabolic_f04
    base: configs/parabolic_channel_elliptic.yaml
    set:
      kernel.f: 0.4
      run.t_end: 400
    grid:
      orientation.name: [fixed, velocity, mean_flow, shear, adaptive]
  - name: parabolic_f04_adaptive_06
    base: configs/parabolic_channel_elliptic.yaml
    set:
      kernel.f: 0.4
      run.t_end: 400
      orientation: {name: adaptive, corotate: false, noise_rest: 0.0}
  - name: parabolic_f04_seeds
    base: configs/parabolic_channel_elliptic.yaml
    seeds: [1, 2]
    set:
      kernel.f: 0.4
      run.t_end: 400
    grid:
      orientation.name: [fixed, adaptive]
  - name: annulus_f06
    base: configs/annulus_elliptic.yaml
    set:
      run.t_end: 400
    grid:
      orientation.name: [velocity, mean_flow, scene, shear, adaptive]
  - name: annulus_f06_adaptive_06
    base: configs/annulus_elliptic.yaml
    set:
      run.t_end: 400
      orientation: {name: adaptive, corotate: false, noise_rest: 0.0}
  - name: annulus_f06_seeds
    base: configs/annulus_elliptic.yaml
    seeds: [1, 2]
    set:
      run.t_end: 400
    grid:
      orientation.name: [scene, adaptive]
  - name: rayleigh_f06
    base: configs/rayleigh_elliptic.yaml
    seeds: [0, 1, 2]
    grid:
      orientation.name: [fixed, mean_flow, adaptive]
  - name: rayleigh_f06_adaptive_06
    base: configs/rayleigh_elliptic.yaml
    set:
      orientation: {name: adaptive, corotate: false, noise_rest: 0.0}
  - name: rayleigh_f06_h13
    base: configs/rayleigh_elliptic.yaml
    seeds: [0, 1, 2]
    set:
      kernel.h: 1.3
    grid:
      orientation.name: [fixed, mean_flow, adaptive]
  - name: taylor_green_f04
    base: configs/taylor_green.yaml
    set:
      kernel.name: elliptic
      kernel.f: 0.4
    grid:
      orientation.name: [velocity, mean_flow, adaptive]
  - name: taylor_green_f04_adaptive_06
    base: configs/taylor_green.yaml
    set:
      kernel.name: elliptic
      kernel.f: 0.4
      orientation: {name: adaptive, corotate: false, noise_rest: 0.0}

metrics: [nu_num, nu_eff_ratio, nu_flux_ratio, nu_delta_ratio, velocity_retention,
          angular_momentum_rel_drift]
figures:
  stability_map: {x: case, y: orientation.name}
