# Cost against accuracy: resolution, the number of corrector iterations N and the kernel, in the
# Rayleigh flow at t = 250, where accuracy is |nu_eff / nu - 1| (the exact answer is 1).
#
#   sphlab study studies/speed_accuracy.yaml --out results/speed_accuracy
#
# 34 runs: the circular kernel, the elliptic one at h = 1.3 dx, WCSPH, projection ISPH, edac
# and tvf (dx = 0.5 has 4 times the particles and twice the steps of dx = 1): 11.1 minutes on
# 2 cores (0.8.0, warm caches; 4.4 minutes at 0.9.0, on a 1.7-2x faster host); docs/speed_accuracy/
# Resolution: the particle spacing dx, with the smoothing length h = dx (the paper's h / dx = 1)
# and the time step in proportion (dt = 0.25 dx: the same CFL number U dt / dx); lengths stay in
# units of the paper's h, so the physical problem (channel height, nu) does not change.
name: speed_accuracy
description: >
  Cost (loop time without compilation, particle-steps per second) against the error of the effective viscosity in the
  Rayleigh flow, over resolution dx (h = dx, dt = 0.25 dx), corrector iterations N and kernel.

base: configs/rayleigh.yaml
set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: m4
    zip:
      scene.dx: [1.0, 0.75, 0.5]
      kernel.h: [1.0, 0.75, 0.5]
      scheme.dt: [0.25, 0.1875, 0.125]
    grid:
      scheme.iterations: [1, 2, 4, 8]

  # The elliptic kernel at h = 1.3 dx, where its minor axis still reaches the next layer.
  - name: elliptic
    set:
      kernel.name: elliptic
      viscosity: {name: transformed, nu: 0.15}
    zip:
      scene.dx: [1.0, 0.75, 0.5]
      kernel.h: [1.3, 0.975, 0.65]
      scheme.dt: [0.25, 0.1875, 0.125]
    grid:
      kernel.f: [0.3, 0.6]
      scheme.iterations: [1, 4]

  # The baseline scheme (issue 8): weakly compressible SPH, circular and best elliptic kernel.
  - name: wcsph
    base: configs/rayleigh_wcsph.yaml
    set:
      viscosity.name: transformed   # Morris for the circular kernel
    zip:                            # the CFL bound takes the kernel's short axis
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]
      scheme.dt: [0.02, 0.015]

  # Projection ISPH (issue 15): circular kernel over resolution at its own stable dt (0.1 dx:
  # the same CFL number, under its bound 0.25 h / U), and the best elliptic kernel at dx = 1.
  # The difference gradient: with the symmetric one dx = 0.5 runs away by t = 0.6 (at dt 0.05
  # and 0.1); at dx = 1 the two give the same nu_eff to 1e-4 (docs/results.md).
  - name: projection_isph
    base: configs/rayleigh_projection_isph.yaml
    set:
      scheme.gradient: difference
    zip:
      scene.dx: [1.0, 0.75, 0.5]
      kernel.h: [1.0, 0.75, 0.5]
      scheme.dt: [0.1, 0.075, 0.05]
  - name: projection_isph_elliptic
    base: configs/rayleigh_projection_isph.yaml
    set:
      kernel: {name: elliptic, f: 0.6, h: 1.3}
      viscosity.name: transformed

  # EDAC and the transport-velocity formulation (issue 15), at their CFL-bound time steps.
  - name: edac
    base: configs/rayleigh_edac.yaml
    set:
      viscosity.name: transformed
    zip:
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]
      scheme.dt: [0.02, 0.015]
  - name: tvf
    base: configs/rayleigh_tvf.yaml
    set:
      viscosity.name: transformed
    zip:
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]
      scheme.dt: [0.02, 0.015]

metrics: [nu_eff_ratio, nu_flux_ratio, nu_delta_ratio, operator_moment, nu_scheme_excess,
          nu_flux_scheme_excess, loop_time_s, particle_steps_per_s, n_particles, n_steps]
figures:
  speed_accuracy:   # against the exact answer, and against each run's own viscous operator
    - {cost: loop_time_s, metric: nu_eff_ratio, target: 1.0}
    - {cost: loop_time_s, metric: nu_eff_ratio, target: operator_moment}
  nu_eff_vs_f: {x: scene.dx, missing_x: 1.0}
  stability_map: {x: scene.dx, y: scheme.iterations}
