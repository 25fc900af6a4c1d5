# The paper's results: Fukunishi et al. 2019, Sec. 3, all four test cases at the paper's
# durations, and the f sweep of the Rayleigh flow.
#
#   sphlab study studies/paper.yaml --out results/paper
#
# Circular kernel (M4) rows: about 3 minutes on 2 cores (estimated from runs of each case at a
# tenth and a twenty-fifth of its duration: uniform flow 33 s per wall model, parabolic flow
# 135 s, Rayleigh flow 8 s per seed, annulus 57 s).
# With the elliptic block below uncommented: about 15 to 20 minutes on 2 cores more.
name: paper
description: >
  Fukunishi et al. 2019, Sec. 3: uniform and parabolic inviscid flow between slip plates, the
  Rayleigh flow (Stokes' first problem) and the free vortex in an annulus, at the paper's time
  steps and durations; conventional against normal-only walls; circular against elliptic kernels.

set:
  run.snapshots: 1    # the final particles, for ParaView (snapshots/*.vtk)
  run.figures: true   # each run's own profile figure (runs/<id>/figures/)

cases:
  # Fig. 7-8: inviscid uniform flow; conventional (full) against normal-only walls.
  - name: uniform
    base: configs/uniform_channel.yaml
    grid:
      wall_model.name: [full, normal_only]

  # Fig. 9-10: inviscid parabolic flow, u(y) at t = 2400; circular kernel.
  - name: parabolic
    base: configs/parabolic_channel.yaml

  # Fig. 11-13: Rayleigh flow, boundary-layer thickness and nu_eff at step 1000 (t = 250);
  # circular kernel (the f = 0 point of the f sweep), over three seeds of the initial jitter.
  - name: rayleigh
    base: configs/rayleigh.yaml
    seeds: [0, 1, 2]

  # Fig. 14-15: free vortex u = 26 / r between slip walls; circular kernel.
  - name: annulus
    base: configs/annulus.yaml

  # ============================================================================================
  # ELLIPTIC KERNEL ROWS: commented out until the elliptic kernel (issue 4) is merged.
  # Uncomment this block (remove one leading '# ' from each line) to add them.
  # ============================================================================================
  # # Fig. 10: the parabolic flow with the elliptic kernel of f = 0.5, axes along the flow.
  # - name: parabolic_elliptic
  #   base: configs/parabolic_channel.yaml
  #   set:
  #     kernel: {name: elliptic, f: 0.5}
  #     orientation: {name: fixed, angle_deg: 0}
  #
  # # Fig. 12-13: the f sweep of the Rayleigh flow, transformed viscosity (Eq. 8-9), for each
  # # orientation strategy (the paper aligns the major axis with the local mean flow).
  # - name: rayleigh_f
  #   base: configs/rayleigh.yaml
  #   set:
  #     kernel.name: elliptic
  #     viscosity: {name: transformed, nu: 0.15}
  #   grid:
  #     kernel.f: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
  #     orientation.name: [fixed, velocity, mean_flow, scene, shear]
  #
  # # Fig. 15: the annulus with the elliptic kernel of f = 0.6, for each orientation strategy
  # # that can follow a curved flow.
  # - name: annulus_elliptic
  #   base: configs/annulus.yaml
  #   set:
  #     kernel: {name: elliptic, f: 0.6}
  #   grid:
  #     orientation.name: [mean_flow, velocity, scene, shear]
  # ============================================================================================

metrics: [nu_eff_ratio, nu_eff_ratio_fixed_offset, nu_delta_ratio, nu_num, velocity_retention,
          psi6_final, density_error_final]
figures:
  nu_eff_vs_f: {x: kernel.f}
  speed_accuracy: {cost: wall_time_s, metric: nu_eff_ratio, target: 1.0}
  stability_map: {x: kernel.f, y: orientation.name}
  profiles: {}
