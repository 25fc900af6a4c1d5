# delta-plus SPH at the scheme table's common dt = 0.02 (circular M4, h = dx = 1, seed 0): the
# shift on and off, with the paper's linear EOS and with WCSPH's Tait EOS (Tait without the
# shift is sphlab's wcsph, bit for bit). Read from nu (nu_*_ratio) and from the viscous
# operator's own zero (operator_moment, nu_*scheme_excess).
#
#   sphlab study examples/sphlab-deltaplus/studies/common_dt.yaml --out results/deltaplus_common_dt
#
# 8 runs: each EOS with the shift and without it, on each flow.
name: deltaplus_common_dt
description: >
  nu_eff / nu of delta-plus SPH with and without its shift, with the linear and Tait EOS,
  on the Rayleigh flow (free erfc fit and momentum flux) and Taylor-Green (decay rate) at
  dt = 0.02, with the viscous operator's own second moment beside each.

set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: rayleigh_deltaplus
    base: configs/rayleigh.yaml
    grid: {scheme.eos: [linear, tait], scheme.shift: [1.0, 0.0]}
  - name: tg_deltaplus
    base: configs/taylor_green.yaml
    grid: {scheme.eos: [linear, tait], scheme.shift: [1.0, 0.0]}

metrics: [nu_eff_ratio, nu_flux_ratio, operator_moment, nu_scheme_excess,
          nu_flux_scheme_excess, amplitude_intercept, shift_max_dx, status, loop_time_s]
# Cost against accuracy, one panel per flow, each from the estimator that reads every one of its
# runs (the shifted Rayleigh profiles are too noisy for the free erfc fit; the flux reads them).
figures:
  speed_accuracy:
    metric: {rayleigh: nu_flux_ratio, taylor_green: nu_eff_ratio}
