# The stopped plate (sphlab-plate's scene) with sphlab's walls and this distribution's
# partial-slip wall: how much the tangential part of the wall's corrector term adds to nu_eff
# on a flow the Rayleigh case never shows (the plate takes momentum back after t_stop).
# 6 runs:  sphlab study examples/sphlab-plate/studies/stopped_plate.yaml --out results/stopped_plate
name: stopped_plate
description: >
  nu_eff / nu of the stopped plate, fitted to the exact two-Rayleigh superposition, for the
  paper's normal-only walls, partial-slip walls keeping half of the tangential corrector term,
  and full walls, at two viscosities.
base:
  scene: {name: stopped_plate, length: 8.0, height: 30.0, t_stop: 50.0, fit_from: 20.0}
  scheme: {name: density_homogenization, dt: 0.25, iterations: 4, bound_fraction: 0.22}
  kernel: {name: m4}
  viscosity: {name: morris, nu: 0.15}
  run: {t_end: 100.0, sample_every: 10.0, snapshots: 0, figures: false}
grid:
  wall_model: [{name: normal_only}, {name: partial_slip, keep: 0.5}, {name: full}]
  viscosity.nu: [0.15, 0.5]
metrics: [nu_eff_ratio, fit_rms, rms_at_nu]
figures:
  profiles: {}
