# Convergence as a first-class result (issue 25, "What to build" 1): every scheme's nu_eff / nu
# as dt -> 0 at fixed dx, and as dx -> 0 with h / dx and the dt rule fixed, on the Rayleigh flow
# and the Taylor-Green vortex. One seed (0); circular M4 kernel, Morris's viscosity, each
# scheme's shipped config (configs/rayleigh*.yaml, configs/taylor_green*.yaml) otherwise.
#
#   sphlab study studies/convergence.yaml --out results/convergence
#
# docs/convergence/ holds its report and figures (sphlab 0.8.0, 2026-12-24: 50 runs, 2 workers
# beside the test suite, 17 min; 1959 s summed over runs).
#
# dt at fixed dx = h = 1: each scheme's documented dt, then dt/2 and dt/4: density
# homogenisation 0.25 (Rayleigh) and 0.1 (Taylor-Green), C at the config's bound_fraction 0.22
# at every dt (C follows dt: C = bound_fraction x its linear bound at that dt, so C dt stays
# 0.39); projection ISPH 0.1 on both; wcsph, edac and tvf 0.02 (their CFL bound
# 0.25 h / (c + U) = 0.0227 at c = 10 U). No dt is dropped: the explicit schemes' dt/4 = 0.005
# is the study's floor and its dearest sweep point (20000 Rayleigh steps, 12000 Taylor-Green
# steps), about a fifth of its particle-steps.
#
# dx = 1, 0.75, 0.5 with h / dx at the config's (1; projection ISPH's configs now ship
# h = 1.3 dx, so its dx cases scale h = 1.3 dx) and dt = dt_0 dx: the Courant numbers U dt / h and,
# for the weakly compressible schemes, c dt / h (c = 10 U at every dx) fixed, the rule every
# scheme's documented dt follows (the CFL bound is ~ h). The viscous bound
# 0.125 h^2 / nu (~ h^2) then tightens faster than dt; at dx = 0.5 nu dt / h^2 is 0.075
# (Rayleigh, DH), 0.03 (Rayleigh, ISPH), 0.006 (Rayleigh, explicit), 0.06 (Taylor-Green, DH
# and ISPH) and 0.012 (Taylor-Green, explicit), all under 0.125. A dt ~ h^2 rule would
# move DH's dt by 4 x over the sweep and mix its dt dependence into the dx sweep.
#
# Sizes and durations (to fit ~30 minutes on 2 cores), in the scenes' absolute units:
# - Rayleigh: periodic length 21 and height 30 (both whole multiples of every dx, so the
#   lattice is exactly dx by dx; the shipped 20 x 37.68 is not), t = 100 (the shipped 250):
#   the free erfc fit and the flux estimate use the samples at t = 25, 50, 75, 100; the layer
#   delta(0.01 U) reaches ~14 units at t = 100, half the height.
# - Taylor-Green: L = 30 (the shipped 50) at nu = 0.3, so Re = U L / nu = 100 as shipped;
#   t = 60, two eddy turnovers L / U: the decay fit uses t = 30 ... 60 every 5 (7 samples;
#   at nu_eff = 1.8 nu A falls to 0.05 A(0) only at t = 63). The glass start, the scene's
#   default (wcsph's config at glass_jitter 0.3).
name: convergence
description: >
  nu_eff / nu as dt -> 0 (dt, dt/2, dt/4 at dx = h = 1) and as dx -> 0 (dx = 1, 0.75, 0.5
  with h = dx and dt proportional to dx) for density homogenisation, WCSPH, projection ISPH, EDAC and the transport-velocity formulation, on the
  Rayleigh flow (free erfc fit and momentum flux, t = 100) and the Taylor-Green vortex (decay
  rate, L = 30, Re = 100, t = 60); circular M4 kernel, Morris's viscosity, seed 0.

set:
  run.snapshots: 0
  run.figures: false

cases:
  # Rayleigh flow
  - name: rayleigh_dh_dt
    base: configs/rayleigh.yaml
    set: &ray {scene.length: 21, scene.height: 30, run.t_end: 100}
    grid: {scheme.dt: [0.25, 0.125, 0.0625]}
  - name: rayleigh_dh_dx
    base: configs/rayleigh.yaml
    set: *ray
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1, 0.75, 0.5], scheme.dt: [0.25, 0.1875, 0.125]}
  - name: rayleigh_wcsph_dt
    base: configs/rayleigh_wcsph.yaml
    set: *ray
    grid: {scheme.dt: [0.02, 0.01, 0.005]}
  - name: rayleigh_wcsph_dx
    base: configs/rayleigh_wcsph.yaml
    set: *ray
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1, 0.75, 0.5], scheme.dt: [0.02, 0.015, 0.01]}
  - name: rayleigh_isph_dt
    base: configs/rayleigh_projection_isph.yaml
    set: *ray
    grid: {scheme.dt: [0.1, 0.05, 0.025]}
  - name: rayleigh_isph_dx
    base: configs/rayleigh_projection_isph.yaml
    set: *ray
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1.3, 0.975, 0.65], scheme.dt: [0.1, 0.075, 0.05]}
  - name: rayleigh_edac_dt
    base: configs/rayleigh_edac.yaml
    set: *ray
    grid: {scheme.dt: [0.02, 0.01, 0.005]}
  - name: rayleigh_edac_dx
    base: configs/rayleigh_edac.yaml
    set: *ray
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1, 0.75, 0.5], scheme.dt: [0.02, 0.015, 0.01]}
  - name: rayleigh_tvf_dt
    base: configs/rayleigh_tvf.yaml
    set: *ray
    grid: {scheme.dt: [0.02, 0.01, 0.005]}
  - name: rayleigh_tvf_dx
    base: configs/rayleigh_tvf.yaml
    set: *ray
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1, 0.75, 0.5], scheme.dt: [0.02, 0.015, 0.01]}
  # Taylor-Green vortex
  - name: tg_dh_dt
    base: configs/taylor_green.yaml
    set: &tg {scene.length: 30, viscosity.nu: 0.3, run.t_end: 60}
    grid: {scheme.dt: [0.1, 0.05, 0.025]}
  - name: tg_dh_dx
    base: configs/taylor_green.yaml
    set: *tg
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1, 0.75, 0.5], scheme.dt: [0.1, 0.075, 0.05]}
  - name: tg_wcsph_dt
    base: configs/taylor_green_wcsph.yaml
    set: *tg
    grid: {scheme.dt: [0.02, 0.01, 0.005]}
  - name: tg_wcsph_dx
    base: configs/taylor_green_wcsph.yaml
    set: *tg
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1, 0.75, 0.5], scheme.dt: [0.02, 0.015, 0.01]}
  - name: tg_isph_dt
    base: configs/taylor_green_projection_isph.yaml
    set: *tg
    grid: {scheme.dt: [0.1, 0.05, 0.025]}
  - name: tg_isph_dx
    base: configs/taylor_green_projection_isph.yaml
    set: *tg
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1.3, 0.975, 0.65], scheme.dt: [0.1, 0.075, 0.05]}
  - name: tg_edac_dt
    base: configs/taylor_green_edac.yaml
    set: *tg
    grid: {scheme.dt: [0.02, 0.01, 0.005]}
  - name: tg_edac_dx
    base: configs/taylor_green_edac.yaml
    set: *tg
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1, 0.75, 0.5], scheme.dt: [0.02, 0.015, 0.01]}
  - name: tg_tvf_dt
    base: configs/taylor_green_tvf.yaml
    set: *tg
    grid: {scheme.dt: [0.02, 0.01, 0.005]}
  - name: tg_tvf_dx
    base: configs/taylor_green_tvf.yaml
    set: *tg
    zip: {scene.dx: [1, 0.75, 0.5], kernel.h: [1, 0.75, 0.5], scheme.dt: [0.02, 0.015, 0.01]}

metrics: [nu_eff_ratio, nu_flux_ratio, nu_delta_ratio, operator_moment, nu_scheme_excess,
          nu_flux_scheme_excess, decay_fit_rms, fit_rms, noise_final, psi6_final, loop_time_s]
figures:
  # expected orders: 1 in dt (the lowest of the schemes' steps: projection ISPH's explicit
  # position update, as these results ran it, is first order); 2 in dx (M4's h^2 smoothing
  # of the flow at fixed h / dx; the operator's own moment at fixed h / dx does not change
  # with dx: the zero, drawn dotted)
  convergence:
    - {x: scheme.dt, metric: nu_eff_ratio, order: 1, cases: ["*_dt"]}
    - {x: scene.dx, metric: nu_eff_ratio, order: 2, cases: ["*_dx"]}
    - {x: scheme.dt, metric: nu_flux_ratio, order: 1, cases: ["rayleigh_*_dt"]}
    - {x: scene.dx, metric: nu_flux_ratio, order: 2, cases: ["rayleigh_*_dx"]}
  # no speed_accuracy: it would put both flows on one axes, and the loop times of runs beside
  # other jobs are no cost of a method
