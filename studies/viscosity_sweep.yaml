# Is a scheme's viscosity error additive (a numerical viscosity added to nu: nu_excess the same
# at every nu) or multiplicative (nu_eff / nu the same at every nu)? The Rayleigh flow and the
# wall-free Taylor-Green vortex over the physical viscosity, for both schemes and both kernels.
#
#   sphlab study studies/viscosity_sweep.yaml --out results/viscosity_sweep
#
# 28 runs; docs/viscosity_sweep/ and docs/results.md ("additive or multiplicative").
name: viscosity_sweep
description: >
  nu_eff / nu and nu_excess = nu_eff - nu against nu, in the Rayleigh flow (t = 250) and the
  Taylor-Green vortex (L = 50, t = 250), for density homogenisation and WCSPH with the circular
  kernel and with the elliptic kernel of f = 0.6 at h = 1.3 spacings.

set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: rayleigh_dh
    base: configs/rayleigh_elliptic.yaml
    grid:
      viscosity.nu: [0.05, 0.1, 0.15, 0.3]
    zip:
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]

  - name: rayleigh_wcsph
    base: configs/rayleigh_wcsph.yaml
    set:
      viscosity.name: transformed   # Morris for the circular kernel
    grid:
      viscosity.nu: [0.05, 0.1, 0.15, 0.3]
    zip:                            # the CFL bound takes the kernel's short axis
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]
      scheme.dt: [0.02, 0.015]

  - name: taylor_green_dh
    base: configs/taylor_green.yaml
    set:
      viscosity.name: transformed
      orientation.name: scene
    grid:
      viscosity.nu: [0.1, 0.25, 0.5, 1.0]
    zip:
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]

  - name: taylor_green_wcsph
    base: configs/taylor_green_wcsph.yaml
    grid:
      viscosity.nu: [0.1, 0.25, 0.5, 1.0]

metrics: [nu_eff_ratio, nu_excess, nu_eff_ratio_fixed_offset, nu_excess_fixed_offset,
          nu_flux_ratio, nu_flux_excess, nu_delta_ratio, amplitude_loss_early, loop_time_s]
figures:
  nu_eff_vs_f: {x: viscosity.nu, missing_x: 0.15, metric: nu_excess}
  stability_map: {x: viscosity.nu, y: kernel.name}
