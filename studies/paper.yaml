# The paper's results: Fukunishi et al. 2019, Sec. 3, all four test cases at the paper's
# durations, the f sweep of the Rayleigh flow per orientation strategy, and every scheme on
# the Rayleigh flow and the Taylor-Green vortex. The other schemes' long channel and annulus
# runs, and the elliptic kernel in them, are studies/schemes.yaml.
#
#   sphlab study studies/paper.yaml --out results/paper
#
# The time it takes on 2 cores is in the README (measured, not estimated).
name: paper
description: >
  Fukunishi et al. 2019, Sec. 3: uniform and parabolic inviscid flow between slip plates, the
  Rayleigh flow (Stokes' first problem) and the free vortex in an annulus, at the paper's time
  steps and durations; conventional against normal-only walls; the elliptic kernel's f sweep
  per orientation strategy; the five schemes on the Rayleigh flow and the Taylor-Green vortex.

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

  # Fig. 12-13: the f sweep of the Rayleigh flow with the transformed viscosity (Eq. 8-9), for
  # each orientation strategy at h = spacing, and for the fixed and mean-flow axes at h = 1.3
  # spacings (where the minor axis still reaches the next particle layer at f = 0.6).
  - name: rayleigh_f
    base: configs/rayleigh_elliptic.yaml
    grid:
      kernel.f: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
      orientation.name: [fixed, velocity, mean_flow, scene, shear]
  # The five schemes on the two viscous flows with the circular kernel, each at its own
  # documented time step (the common-dt comparison is studies/common_dt.yaml, the curves over
  # dt and dx studies/convergence.yaml; the elliptic kernel with the other schemes is
  # studies/schemes.yaml). Projection ISPH at its own stable dt = 0.1.
  - name: rayleigh_wcsph
    base: configs/rayleigh_wcsph.yaml
  - name: rayleigh_projection_isph
    base: configs/rayleigh_projection_isph.yaml
  - name: rayleigh_edac
    base: configs/rayleigh_edac.yaml
  - name: rayleigh_tvf
    base: configs/rayleigh_tvf.yaml
  # The wall-free Taylor-Green vortex at Re = U L / nu = 100, L = 30 (the convergence study's
  # box; the shipped configs' L = 50 is studies/common_dt.yaml) for five turnovers, glass start.
  - name: taylor_green
    base: configs/taylor_green.yaml
    set: &tg30 {scene.length: 30, viscosity.nu: 0.3, run.t_end: 150}
  - name: taylor_green_wcsph
    base: configs/taylor_green_wcsph.yaml
    set: *tg30
  - name: taylor_green_projection_isph
    base: configs/taylor_green_projection_isph.yaml
    set: *tg30
  - name: taylor_green_edac
    base: configs/taylor_green_edac.yaml
    set: *tg30
  - name: taylor_green_tvf
    base: configs/taylor_green_tvf.yaml
    set: *tg30

# nu_delta_ratio is the paper's own estimator (delta(0.01 U)); the others: docs/metrics.md.
# nu_scheme_excess: nu_eff - M nu, from the viscous operator's own zero M (operator_moment).
metrics: [nu_delta_ratio, nu_eff_ratio, wall_offset, nu_eff_ratio_fixed_offset, nu_flux_ratio,
          operator_moment, nu_scheme_excess, nu_num, velocity_retention,
          angular_momentum_rel_drift, psi6_final, corrector_mach]
figures:
  nu_eff_vs_f: {x: kernel.f, cases: [rayleigh, rayleigh_f]}
  # Against the exact answer, and against each run's own viscous operator (the scheme's own
  # numerical viscosity: speed_accuracy_2.png).
  speed_accuracy:
    - {cost: loop_time_s, metric: nu_eff_ratio, target: 1.0}
    - {cost: loop_time_s, metric: nu_eff_ratio, target: operator_moment}
  stability_map: {x: kernel.f, y: orientation.name}
  profiles: {max_series: 9}
