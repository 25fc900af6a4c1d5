# Walls at the surface: the no-slip treatment and the wall particles' density in the pair
# terms, each against the behaviour of sphlab <= 0.2, in the Rayleigh flow (where the no-slip
# plane decides every wall-bounded nu_eff) and the inviscid uniform flow (where conventional
# walls drag a slip flow).
#
#   sphlab study studies/walls.yaml --out results/walls
#
# 28 runs; docs/walls/ and docs/results.md ("Walls at the surface"), docs/decisions.md.
name: walls
description: >
  wall_model.no_slip (adami ghost velocities, or wall particles at the wall's velocity) and
  wall_model.wall_density (the wall particle's own summation density, or the fluid particle's
  mirror) in the Rayleigh flow with the circular kernel and the elliptic kernel of f = 0.6 at
  h = 1.3 spacings (three seeds), and in the inviscid uniform flow with both wall models.

set:
  run.snapshots: 0
  run.figures: false

cases:
  - name: rayleigh
    base: configs/rayleigh_elliptic.yaml
    seeds: [0, 1, 2]
    grid:
      wall_model.no_slip: [adami, wall_velocity]
      wall_model.wall_density: [summation, mirror]
    zip:
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]

  - name: uniform
    base: configs/uniform_channel.yaml
    grid:
      wall_model.name: [full, normal_only]
      wall_model.wall_density: [summation, mirror]

metrics: [nu_eff_ratio, wall_offset, nu_eff_ratio_fixed_offset, nu_flux_ratio,
          nu_flux_ratio_inner, nu_flux_ratio_outer, nu_delta_ratio, fit_rms,
          velocity_retention, near_wall_retention]
figures:
  profiles: {}     # the uniform flow per wall model and density: the paper's Fig. 8
