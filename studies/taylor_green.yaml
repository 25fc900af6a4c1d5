# The wall-free viscosity benchmark: the Taylor-Green vortex (L = 50 spacings, U = 1, Re = 100,
# five eddy turnovers) for every scheme and kernel, the elliptic one with each orientation
# strategy that can follow a flow with no single direction.
#
#   sphlab study studies/taylor_green.yaml --out results/taylor_green
#
# 11 runs; docs/taylor_green/ and docs/results.md ("Taylor-Green").
name: taylor_green
description: >
  nu_eff / nu from the decay rate of the Taylor-Green vortex's amplitude after one eddy
  turnover, the start-up transient (intercept) and the viscous operator's own zero, for density
  homogenisation and WCSPH with circular and elliptic kernels (f = 0.6 at h = 1.3 spacings, and
  at h = spacing), edac and tvf.

set:
  run.snapshots: 1
  run.figures: true

cases:
  - name: dh_m4
    base: configs/taylor_green.yaml
  - name: dh_m4_h13
    base: configs/taylor_green.yaml
    set:
      kernel.h: 1.3
  - name: dh_elliptic
    base: configs/taylor_green.yaml
    set:
      kernel: {name: elliptic, f: 0.6, h: 1.3}
      viscosity.name: transformed
    grid:
      orientation.name: [velocity, mean_flow, scene]
  - name: dh_elliptic_h1
    base: configs/taylor_green.yaml
    set:
      kernel: {name: elliptic, f: 0.6, h: 1.0}
      viscosity.name: transformed
      orientation.name: scene
  - name: wcsph_m4
    base: configs/taylor_green_wcsph.yaml
  - name: wcsph_elliptic
    base: configs/taylor_green_wcsph.yaml
    set:
      kernel: {name: elliptic, f: 0.6, h: 1.3}
      viscosity.name: transformed
      orientation.name: scene
      scheme.dt: 0.015
  # Issue 15: EDAC (from the scene's exact initial pressure, and from the equilibrium) and
  # the transport-velocity formulation, circular M4 at h = spacing, dt = 0.02 (CFL).
  - name: edac_m4
    base: configs/taylor_green_edac.yaml
    grid:
      scheme.initial_pressure: [scene, equilibrium]
  - name: tvf_m4
    base: configs/taylor_green_tvf.yaml

metrics: [nu_eff_ratio, nu_excess, operator_moment, nu_scheme_excess, amplitude_loss_early,
          amplitude_intercept, decay_fit_rms, mode_rms, psi6_final, loop_time_s,
          particle_steps_per_s]
figures:
  speed_accuracy: {cost: loop_time_s, metric: nu_eff_ratio, target: 1.0}
  profiles: {}
