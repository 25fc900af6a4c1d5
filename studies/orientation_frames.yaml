# Orientation in a moving frame, and adaptive's two modes on flows that set none of its
# parameters (issue 25, "What to build" 7). adaptive's defaults were chosen on the parabolic
# channel, the annulus and the Rayleigh flow (studies/flow_agnostic.yaml); here it runs on the
# Taylor-Green vortex, at rest and in a frame moving at U (scene.frame_velocity 0 and 1), and
# on the stopped plate of examples/sphlab-plate (install it first: pip install -e
# examples/sphlab-plate), with its axes from the smoothed velocity (follow: velocity, the
# default) and from its gradient (follow: gradient), beside the fixed axis and `shear`.
#
#   sphlab study studies/orientation_frames.yaml --out results/orientation_frames
#
# 34 runs (Taylor-Green on seeds 0-2), density homogenisation at its shipped settings. A boost
# of 1e-6 U changes nothing but the round-off: where it moves a result as much as U does,
# that is the chaos of the run amplifying round-off, not a dependence on the frame.
name: orientation_frames
description: >
  Elliptic-kernel orientation strategies on the Taylor-Green vortex in a frame at rest and in
  one moving at U, and on the stopped plate: nu_eff / nu in the frame of the flow, for
  adaptive's velocity and gradient axes beside the fixed axis and shear.

set:
  run.snapshots: 0
  run.figures: false

cases:
  # configs/taylor_green.yaml (L = 50, nu = 0.5, Re 100, dt = 0.1) with flow_agnostic's
  # elliptic kernel f = 0.4 at h = dx, to t = 150 (three turnovers; the decay fit from L/U on),
  # and the transformed viscosity: Morris's operator with an elliptic kernel is anisotropic,
  # its zero (operator_moment) then depends on the axes, and a comparison of axes would read it.
  # Three seeds of the glass start, at rest and at U: a frame dependence is what a boost moves
  # beyond the spread of the seeds
  - name: taylor_green_f04
    base: configs/taylor_green.yaml
    seeds: [0, 1, 2]
    set:
      kernel: {name: elliptic, f: 0.4}
      viscosity: {name: transformed, nu: 0.5}
      run.t_end: 150
    grid:
      scene.frame_velocity: [0.0, 1.0]
      orientation: [{name: fixed}, {name: adaptive}, {name: adaptive, follow: gradient},
                    {name: shear}]
  # a boost of 1e-6 U on seed 0: the round-off a boost brings and nothing else
  - name: taylor_green_f04_roundoff
    base: configs/taylor_green.yaml
    set:
      kernel: {name: elliptic, f: 0.4}
      viscosity: {name: transformed, nu: 0.5}
      run.t_end: 150
      scene.frame_velocity: 1.0e-6
    grid:
      orientation: [{name: fixed}, {name: adaptive}, {name: adaptive, follow: gradient},
                    {name: shear}]
  # the stopped plate of examples/sphlab-plate/studies/stopped_plate.yaml, with the elliptic
  # kernel at the Rayleigh flow's best setting (f = 0.6, h = 1.3; length 10: the 8 of that
  # study is under the periodic length the elliptic support needs)
  - name: stopped_plate_f06_h13
    base:
      scene: {name: stopped_plate, length: 10.0, height: 30.0, t_stop: 50.0, fit_from: 20.0}
      scheme: {name: density_homogenization, dt: 0.25, iterations: 4, bound_fraction: 0.22}
      kernel: {name: elliptic, f: 0.6, h: 1.3}
      viscosity: {name: transformed, nu: 0.15}
      run: {t_end: 100.0, sample_every: 10.0}
    grid:
      orientation: [{name: fixed}, {name: adaptive}, {name: adaptive, follow: gradient},
                    {name: shear}]
  # the Rayleigh flow at the same kernel: the gradient mode where the defaults were set
  - name: rayleigh_f06_h13
    base: configs/rayleigh_elliptic.yaml
    set:
      kernel.h: 1.3
    grid:
      orientation: [{name: adaptive}, {name: adaptive, follow: gradient}]

metrics: [nu_eff_ratio, operator_moment, nu_scheme_excess, nu_flux_ratio, nu_delta_ratio,
          amplitude_intercept, fit_rms, noise_final, loop_time_s]
# nu_eff / nu against the boost per strategy, mean and spread over the three seeds
figures:
  nu_eff_vs_f: {x: scene.frame_velocity, cases: [taylor_green_f04]}
