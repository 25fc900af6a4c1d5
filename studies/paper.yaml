# The paper's results: Fukunishi et al. 2019, Sec. 3, all four test cases at the paper's
# durations, and the f sweep of the Rayleigh flow.
#
#   sphlab study studies/paper.yaml --out results/paper
#
# The time it takes on 2 cores is in the README (measured, not estimated).
name: paper
description: >
  Fukunishi et al. 2019, Sec. 3: uniform and parabolic inviscid flow between slip plates, the
  Rayleigh flow (Stokes' first problem) and the free vortex in an annulus, at the paper's time
  steps and durations; conventional against normal-only walls; circular against elliptic kernels.

set:
  run.snapshots: 1    # the final particles, for ParaView (snapshots/snapshots.pvd)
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

  # Fig. 10: the parabolic flow with the elliptic kernel of f = 0.5, axes along the flow, at the
  # paper's h = spacing and at h = 1.3 spacings.
  - name: parabolic_elliptic
    base: configs/parabolic_channel_elliptic.yaml
    grid:
      kernel.h: [1.0, 1.3]

  # Fig. 12-13: the f sweep of the Rayleigh flow with the transformed viscosity (Eq. 8-9), for
  # each orientation strategy at h = spacing, and for the fixed and mean-flow axes at h = 1.3
  # spacings (where the minor axis still reaches the next particle layer at f = 0.6).
  - name: rayleigh_f
    base: configs/rayleigh_elliptic.yaml
    grid:
      kernel.f: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
      orientation.name: [fixed, velocity, mean_flow, scene, shear]
  - name: rayleigh_f_h13
    base: configs/rayleigh_elliptic.yaml
    set:
      kernel.h: 1.3
    grid:
      kernel.f: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
      orientation.name: [fixed, mean_flow]

  # Fig. 15: the annulus with the elliptic kernel of f = 0.6, for each strategy that can follow
  # a curved flow (scene: the analytic azimuthal direction, an upper bound), and the circular
  # kernel at h = 1.3 for the comparison at that resolution.
  - name: annulus_elliptic
    base: configs/annulus_elliptic.yaml
    grid:
      orientation.name: [mean_flow, velocity, scene, shear]
  - name: annulus_h13
    base: configs/annulus_elliptic.yaml
    set:
      kernel.h: 1.3
    grid:
      kernel.f: [0.0, 0.6]
      orientation.name: [mean_flow, scene]

  # The best Rayleigh combinations above, over five seeds of the initial jitter.
  - name: rayleigh_best
    base: configs/rayleigh_elliptic.yaml
    set:
      kernel.h: 1.3
    grid:
      orientation.name: [fixed, mean_flow]
    seeds: [0, 1, 2, 3, 4]

  # The baseline scheme (issue 8): weakly compressible SPH on the Rayleigh flow, with the
  # circular kernel and with the best elliptic kernel, and on the parabolic channel.
  - name: rayleigh_wcsph
    base: configs/rayleigh_wcsph.yaml
    set:
      viscosity.name: transformed   # Morris for the circular kernel
    zip:                            # the CFL bound takes the kernel's short axis
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]
      scheme.dt: [0.02, 0.015]
  - name: parabolic_wcsph
    base: configs/parabolic_channel_wcsph.yaml

  # Projection ISPH (issue 15): a pressure Poisson equation per step, at its own stable dt
  # (0.1: under its CFL bound 0.25 h / U = 0.25, 0.21 for the elliptic kernel's minor axis
  # at h = 1.3, f = 0.6), on the Rayleigh flow with the circular and the best elliptic kernel
  # (as the WCSPH rows), and on the three other paper scenes at their own durations.
  - name: rayleigh_projection_isph
    base: configs/rayleigh_projection_isph.yaml
    set:
      viscosity.name: transformed   # Morris for the circular kernel
    zip:
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]
  - name: scenes_projection_isph
    base: configs/rayleigh_projection_isph.yaml
    set:
      viscosity: {name: none, nu: 0.0}
      run.t_end: null               # each scene's own (paper) duration
    grid:
      scene.name: [uniform_channel, parabolic_channel, annulus]

  # Issue 15: EDAC (Ramachandran & Puri 2019) and the transport-velocity formulation (Adami,
  # Hu & Adams 2013) on the Rayleigh flow, circular and best elliptic kernel, at their CFL-bound
  # time steps (the elliptic kernel's short axis 0.82 gives 0.0187: dt = 0.015), and on the
  # parabolic channel and the Taylor-Green vortex with the circular kernel.
  - name: rayleigh_edac
    base: configs/rayleigh_edac.yaml
    set:
      viscosity.name: transformed   # Morris for the circular kernel
    zip:
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]
      scheme.dt: [0.02, 0.015]
  - name: rayleigh_tvf
    base: configs/rayleigh_tvf.yaml
    set:
      viscosity.name: transformed
    zip:
      kernel: [{name: m4}, {name: elliptic, f: 0.6, h: 1.3}]
      scheme.dt: [0.02, 0.015]
  - name: parabolic_edac
    base: configs/parabolic_channel.yaml
    set:
      scheme: {name: edac, dt: 0.02}
  - name: parabolic_tvf
    base: configs/parabolic_channel.yaml
    set:
      scheme: {name: tvf, dt: 0.02}
  - name: uniform_edac
    base: configs/uniform_channel.yaml
    set:
      scheme: {name: edac, dt: 0.02}
  # tvf's uniform channel at its own stable step, dt = 0.01 (docs/decisions.md, "tvf's time
  # step in a uniform flow"): Adami's stress carries U (v~ - v), and v~ - v = dt/2 b, so the
  # velocity noise that the first layer's sliding over the wall rows feeds grows with dt; at
  # 0.02 the profile noise passes the monitor's 0.05 (t = 150), at 0.01 it stays under 0.038
  # to t = 500 on seeds 0-2.
  - name: uniform_tvf
    base: configs/uniform_channel.yaml
    set:
      scheme: {name: tvf, dt: 0.01}
  # tvf's two transport corrections trade the channels (docs/decisions.md): at dt = 0.02
  # Adami's stress (the default) ends the uniform channel unstable, the advective one (here)
  # drags the parabolic channel; both rows, so that the table shows the trade.
  - name: channels_tvf_advective
    base: configs/uniform_channel.yaml
    grid:
      scene.name: [uniform_channel, parabolic_channel]
    set:
      scheme: {name: tvf, dt: 0.02, stress: advective}
  # EDAC with its defaults, the average-pressure subtraction on: ok at t = 1000 since its
  # transport correction is the advective one (docs/results.md, "Stability at the paper's
  # durations"; with Adami's stress it ran away at t = 79-81).
  - name: annulus_edac
    base: configs/annulus.yaml
    set:
      scheme: {name: edac, dt: 0.02}
  - name: annulus_tvf
    base: configs/annulus.yaml
    set:
      scheme: {name: tvf, dt: 0.02}
  - name: taylor_green_edac
    base: configs/taylor_green_edac.yaml
  - name: taylor_green_tvf
    base: configs/taylor_green_tvf.yaml

# nu_delta_ratio is the paper's own estimator (delta(0.01 U)); the others: docs/results.md
metrics: [nu_delta_ratio, nu_eff_ratio, wall_offset, nu_eff_ratio_fixed_offset, nu_flux_ratio,
          nu_excess, nu_num, velocity_retention, angular_momentum_rel_drift, psi6_final,
          corrector_mach]
figures:
  nu_eff_vs_f: {x: kernel.f}
  speed_accuracy: {cost: loop_time_s, metric: nu_eff_ratio, target: 1.0}
  stability_map: {x: kernel.f, y: orientation.name}
  profiles: {max_series: 9}
