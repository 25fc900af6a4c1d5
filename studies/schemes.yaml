# The long flows for every scheme and for the elliptic kernel: the paper's channels and
# annulus at their durations (t = 1000-2400) with WCSPH, projection ISPH, EDAC and TVF;
# density homogenisation with the elliptic kernel in the parabolic channel and the annulus
# (the paper's Fig. 10 and 15) and at h = 1.3 on the Rayleigh flow; the other schemes with the
# best elliptic kernel on the Rayleigh flow. studies/paper.yaml has the paper's four cases with the circular
# kernel and every scheme on the Rayleigh flow and Taylor-Green.
#
#   sphlab study studies/schemes.yaml --out results/schemes
#
# The time it takes on 2 cores is in studies/README.md (measured).
name: schemes
description: >
  The paper's channels and annulus at their durations for every scheme, and the elliptic
  kernel in the parabolic channel and the annulus: stability at long times, profile retention,
  numerical viscosity of the inviscid flows (nu_num) and angular momentum.

set:
  run.snapshots: 1
  run.figures: true

cases:
  # The Rayleigh flow's f sweep at h = 1.3 spacings for the fixed and mean-flow axes (where the
  # minor axis still reaches the next particle layer at f = 0.6), the best combinations over
  # three seeds, and the other schemes with the best elliptic kernel (f = 0.6, h = 1.3; the
  # CFL bound takes the kernel's short axis 0.82: dt = 0.015 for the explicit schemes).
  - name: rayleigh_f_h13
    base: configs/rayleigh_elliptic.yaml
    set:
      kernel.h: 1.3
    grid:
      kernel.f: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
      orientation.name: [fixed, mean_flow]

  - name: rayleigh_best
    base: configs/rayleigh_elliptic.yaml
    set:
      kernel.h: 1.3
    grid:
      orientation.name: [fixed, mean_flow]
    seeds: [0, 1, 2]

  - name: rayleigh_elliptic_schemes
    base: configs/rayleigh_wcsph.yaml
    set:
      kernel: {name: elliptic, f: 0.6, h: 1.3}
      viscosity.name: transformed
    zip:
      scheme: [{name: wcsph, dt: 0.015}, {name: projection_isph, dt: 0.1},
               {name: edac, dt: 0.015}, {name: tvf, dt: 0.015}]

  # Fig. 10: the parabolic flow with the elliptic kernel of f = 0.5, axes along the flow, at the
  # paper's h = spacing and at h = 1.3 spacings.
  - name: parabolic_elliptic
    base: configs/parabolic_channel_elliptic.yaml
    grid:
      kernel.h: [1.0, 1.3]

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

  # Weakly compressible SPH (the baseline) in the parabolic channel.
  - name: parabolic_wcsph
    base: configs/parabolic_channel_wcsph.yaml

  # Projection ISPH, a pressure Poisson equation per step, at its own stable dt (0.1, under
  # its CFL bound 0.25 h / U = 0.25), inviscid, on the three other paper scenes at their own
  # durations.
  - name: scenes_projection_isph
    base: configs/rayleigh_projection_isph.yaml
    set:
      viscosity: {name: none, nu: 0.0}
      run.t_end: null               # each scene's own (paper) duration
    grid:
      scene.name: [uniform_channel, parabolic_channel, annulus]

  # EDAC (Ramachandran & Puri 2019) and the transport-velocity formulation (Adami, Hu & Adams
  # 2013) in the channels and the annulus, circular kernel, at their CFL-bound dt = 0.02.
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
  # tvf's uniform channel at dt = 0.01 (docs/decisions.md, "tvf's time step in a uniform flow"):
  # Adami's stress makes the scheme frame dependent, fluid moving at U picks up
  # U (dt/2) div b from the background-pressure push, so the noise grows with dt; at 0.02 it
  # passes the monitor's 0.05 (t = 150). dt = 0.01 also halves TVF's own regularisation.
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

metrics: [nu_eff_ratio, nu_flux_ratio, nu_scheme_excess, nu_num, nu_num_rms, velocity_retention, near_wall_retention, profile_rms_deviation,
          angular_momentum_rel_drift, density_error_final, noise_final, psi6_final]
figures:
  nu_eff_vs_f: {x: kernel.f, cases: [rayleigh_f_h13, rayleigh_best]}
  stability_map: {x: kernel.f, y: orientation.name}
  profiles: {max_series: 9}
