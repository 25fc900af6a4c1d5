# The elliptic kernel at f = 0.8 and h = 1.3 spacings in the three scenes of the paper with a
# flow (issue 14, item 3), at the paper's durations, over five seeds of the initial jitter:
# how often each ends unstable, why, and the spread of nu_eff / nu_num where it does not.
# The paper reports noise above f = 0.7; sphlab 0.4.0 lost particles through the walls there.
# The same three cases at h = 1.83 (the *_h183 cases) give f = 0.8 the minor-axis reach of
# f = 0.6 at h = 1.3, 2 h sqrt(1 - f) = 1.64 spacings: if that reach is what bounds f, these
# run; the channel and the annulus there to t = 400 (a cost cap: h = 1.83 has twice the
# neighbours of h = 1.3).
#
#   sphlab study studies/flat08.yaml --out results/flat08
#
# 30 runs; docs/flat08/
name: flat08
description: >
  Elliptic kernel f = 0.8, h = 1.3 spacings: the Rayleigh flow (fixed axes), the parabolic
  channel (fixed axes) and the annulus (mean-flow axes, torque-free corrector), five seeds
  each, at the paper's durations; and the same at h = 1.83 (the minor-axis reach of f = 0.6
  at h = 1.3), the channel and the annulus to t = 400.

seeds: [0, 1, 2, 3, 4]
set:
  run.snapshots: 0
  run.figures: false
  kernel.f: 0.8
  kernel.h: 1.3

cases:
  - name: rayleigh_f08
    base: configs/rayleigh_elliptic.yaml
  - name: parabolic_f08
    base: configs/parabolic_channel_elliptic.yaml
  - name: annulus_f08
    base: configs/annulus_elliptic.yaml
  - name: rayleigh_f08_h183
    base: configs/rayleigh_elliptic.yaml
    set:
      kernel.h: 1.83
  - name: parabolic_f08_h183
    base: configs/parabolic_channel_elliptic.yaml
    set:
      kernel.h: 1.83
      run.t_end: 400
  - name: annulus_f08_h183
    base: configs/annulus_elliptic.yaml
    set:
      kernel.h: 1.83
      run.t_end: 400

metrics: [nu_eff_ratio, nu_num, velocity_retention, angular_momentum_rel_drift]
figures:
  stability_map: {x: seed, y: case}
