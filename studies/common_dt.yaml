# The scheme table on equal footing: every scheme at one time step, dt = 0.02 (the explicit
# schemes' CFL step), beside each scheme at its own largest documented dt, on the Rayleigh flow
# and the Taylor-Green vortex (circular M4, h = dx = 1, seed 0). DH keeps C at its bound
# fraction (scheme.bound_fraction: C follows dt); tvf with Adami's stress and with the
# advective one. Every viscosity is read from nu (nu_*_ratio, nu_*excess) and from the
# operator's own zero (operator_moment, nu_*scheme_excess).
#
#   sphlab study studies/common_dt.yaml --out results/common_dt
#
# 16 runs (15 min on one worker beside the test suite); docs/common_dt/ and docs/results.md.
name: common_dt
description: >
  nu_eff / nu of every scheme at a common dt = 0.02 and at its own largest documented dt,
  on the Rayleigh flow (free erfc fit and momentum flux) and Taylor-Green (decay rate), with
  the viscous operator's own second moment beside each.

set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: rayleigh_dh
    base: configs/rayleigh.yaml
    grid: {scheme.dt: [0.25, 0.02]}
  - name: rayleigh_isph
    base: configs/rayleigh_projection_isph.yaml
    grid: {scheme.dt: [0.1, 0.02]}
  - name: rayleigh_wcsph
    base: configs/rayleigh_wcsph.yaml
  - name: rayleigh_edac
    base: configs/rayleigh_edac.yaml
  - name: rayleigh_tvf
    base: configs/rayleigh_tvf.yaml
    grid: {scheme.stress: [conservative, advective]}
  - name: tg_dh
    base: configs/taylor_green.yaml
    grid: {scheme.dt: [0.1, 0.02]}
  - name: tg_isph
    base: configs/taylor_green_projection_isph.yaml
    grid: {scheme.dt: [0.1, 0.02]}
  - name: tg_wcsph
    base: configs/taylor_green_wcsph.yaml
  - name: tg_edac
    base: configs/taylor_green_edac.yaml
  - name: tg_tvf
    base: configs/taylor_green_tvf.yaml
    grid: {scheme.stress: [conservative, advective]}

metrics: [nu_eff_ratio, nu_flux_ratio, operator_moment, nu_scheme_excess,
          nu_flux_scheme_excess, amplitude_intercept, status, loop_time_s]
# nu_eff / nu against dt for the schemes run at two time steps (DH, projection ISPH), one panel
# per flow; no cost-accuracy chart (it would put both flows on one error axis).
figures:
  convergence:
    - {x: scheme.dt, metric: nu_eff_ratio, order: 1}
