# A smoke study: every case and every report section on small scenes and short times.
# Under two minutes on 2 cores (most of it numba compiling in each worker):
#   sphlab study studies/quick.yaml --out results/quick
# The numbers are not physics (the scenes are a fraction of the paper's and the runs short):
# see studies/paper.yaml for that.
name: quick
description: >
  Smoke test of the study runner: the four paper cases on small scenes for short times,
  a 2 x 2 sweep of the Rayleigh flow over N and dt, and both wall models in the uniform flow.

set:
  run.snapshots: 0
  run.figures: false
  scheme.relax_steps: 20

cases:
  - name: rayleigh
    base: configs/rayleigh.yaml
    set:
      scene.length: 8
      scene.height: 16
      run.t_end: 20
      run.sample_every: 2.5
      scene.fit_from: 5
    grid:
      scheme.iterations: [1, 4]
      scheme.dt: [0.25, 0.5]

  - name: uniform
    base: configs/uniform_channel.yaml
    set:
      scene.length: 8
      scene.height: 16
      run.t_end: 10
      run.sample_every: 2
    grid:
      wall_model.name: [full, normal_only]

  - name: parabolic
    base: configs/parabolic_channel.yaml
    set:
      scene.length: 8
      run.t_end: 10
      run.sample_every: 2

  - name: annulus
    base: configs/annulus.yaml
    set:
      scene.r_in: 10
      scene.r_out: 18
      scene.circulation: 10   # u = 1 at the inner wall, as in the paper
      run.t_end: 20
      run.sample_every: 4

metrics: [nu_eff_ratio, nu_delta_ratio, nu_num, velocity_retention, psi6_final]
figures:
  nu_eff_vs_f: {}
  speed_accuracy: {}
  stability_map: {x: scheme.iterations, y: scheme.dt}
  profiles: {}
