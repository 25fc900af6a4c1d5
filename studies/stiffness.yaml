# Comparable stiffness: the corrector's strength at a fixed C dt (sphlab <= 0.2), at a fixed
# fraction of its linear stability bound (the shipped configs), and at a fixed effective Mach
# number of long waves in the kernel's weakest direction, in the Rayleigh flow.
#
#   sphlab study studies/stiffness.yaml --out results/stiffness
#
# 12 runs; docs/stiffness/ and docs/results.md ("comparable stiffness"); the derivation is in
# sphlab/schemes/corrector_stability.py and docs/decisions.md.
name: stiffness
description: >
  nu_eff / nu of the Rayleigh flow with C set three ways (C dt = 0.4; 0.22 of the linear
  stability bound; Mach 0.2 in the weakest direction) for the circular kernel and the elliptic
  kernel of f = 0.6, at h = spacing and h = 1.3 spacings.

base: configs/rayleigh_elliptic.yaml
set:
  run.snapshots: 0
  run.figures: false
  scheme.bound_fraction: null

cases:
  - name: fixed_c
    set: {scheme.correction: 1.6}
    zip: &kernels
      kernel: [{name: m4, h: 1.0}, {name: m4, h: 1.3}, {name: elliptic, f: 0.6, h: 1.0},
               {name: elliptic, f: 0.6, h: 1.3}]
  - name: bound_fraction
    set: {scheme.bound_fraction: 0.22}
    zip: *kernels
  - name: mach
    set: {scheme.mach: 0.2}
    zip: *kernels

metrics: [corrector_C, corrector_bound_fraction, corrector_mach, nu_eff_ratio, wall_offset,
          nu_eff_ratio_fixed_offset, nu_flux_ratio, nu_delta_ratio, density_error_final]
figures:
  stability_map: {x: kernel.h, y: kernel.name}
