# Galilean invariance (issue 25, "What to build" 4): every scheme on the same flow set in a frame
# at rest and in a frame moving at U (scene.frame_velocity: 0 and 1, U = 1): the uniform channel
# between slip walls (fluid at U + Uf, both walls at Uf) and the Taylor-Green vortex (the mode
# plus Uf). Profiles and measures are taken in the frame that moves with the flow, so a
# Galilean-invariant scheme gives the same row at both values; tests/test_galilean_channel.py
# checks the channel to round-off on a small strip.
#
#   sphlab study studies/galilean.yaml --out results/galilean
#
# 30 runs, shortened (channel t = 100, Taylor-Green t = 100: two eddy turnovers, the decay fit
# from L/U = 50 on). Measured: the 18 channel runs took 8.2 min with one worker on 2026-12-24's
# loaded 2-core machine, ~4 min of it numba compiling on a cold cache; the 12 Taylor-Green runs
# are estimated at ~10 min more (5-90 s each), so ~10-12 min on 2 cores, two runs at a time.
#
# Reading it: the runs are chaotic, so round-off differences between the two frames grow
# (~100x per 25 time units in the channel; density homogenisation's two frames agree to 1e-5
# relative at t = 100). The kick-drift-kick schemes (wcsph, edac, tvf) also take their first
# relaxation step with the initial velocity (sphlab.run sets it before the relaxation), so
# their two frames start ~1e-5 U apart (t = 25) and the chaos makes that a different
# realisation by t = 100 (wcsph, tvf advective: profile_rms_deviation 6.5e-4 / 6.4e-4 and
# 0.0098 / 0.0116): compare such rows with their seed spread, not with each other to the digit
# (the test relaxes at rest and finds round-off). Frame dependence proper: tvf with Adami's
# stress (sphlab/schemes/transport.py, "stress": unstable at t = 25 at Uf = U against ok at
# Uf = 0), and projection ISPH's shift D ~ |v| (density_error_final 0.0057 against 0.0111;
# shift 0: identical).
name: galilean
description: >
  Each scheme on the uniform channel and the Taylor-Green vortex in a frame at rest and in a
  frame moving at U (scene.frame_velocity 0 and 1): profile noise, velocity retention and
  nu_eff / nu in the frame of the flow, which a Galilean-invariant scheme keeps.

set:
  run.snapshots: 0
  run.figures: false
  run.t_end: 100

grid:
  scene.frame_velocity: [0.0, 1.0]

cases:
  # The uniform channel (configs/uniform_channel.yaml, the paper's normal-only walls): density
  # homogenisation as shipped (dt = 0.05); the other schemes with their Rayleigh configs'
  # settings (configs/rayleigh_<scheme>.yaml) and no viscosity, as studies/paper.yaml's rows.
  - name: uniform_dh
    base: configs/uniform_channel.yaml
  - name: uniform_wcsph
    base: configs/rayleigh_wcsph.yaml
    set: &channel
      scene: {name: uniform_channel}
      viscosity: {name: none, nu: 0.0}
      run.sample_every: 25
  - name: uniform_projection_isph    # shift 2 (shipped) and off: the shift D ~ |v| is frame-bound
    base: configs/rayleigh_projection_isph.yaml
    set: *channel
    grid:
      scheme.shift: [2.0, 0.0]
  - name: uniform_edac
    base: configs/rayleigh_edac.yaml
    set: *channel
  # tvf: Adami's stress (shipped) and the advective form at dt = 0.02; Adami's at the paper
  # row's dt = 0.01 (studies/paper.yaml, uniform_tvf); Adami's without background pressure.
  - name: uniform_tvf
    base: configs/rayleigh_tvf.yaml
    set: *channel
    grid:
      scheme.stress: [conservative, advective]
  - name: uniform_tvf_dt01
    base: configs/rayleigh_tvf.yaml
    set:
      <<: *channel
      scheme.dt: 0.01
  - name: uniform_tvf_no_background
    base: configs/rayleigh_tvf.yaml
    set:
      <<: *channel
      scheme.background: 0.0

  # The Taylor-Green vortex, each scheme's shipped config (configs/taylor_green*.yaml).
  - name: taylor_green_dh
    base: configs/taylor_green.yaml
  - name: taylor_green_wcsph
    base: configs/taylor_green_wcsph.yaml
  - name: taylor_green_projection_isph
    base: configs/taylor_green_projection_isph.yaml
  - name: taylor_green_edac
    base: configs/taylor_green_edac.yaml
  - name: taylor_green_tvf
    base: configs/taylor_green_tvf.yaml
    grid:
      scheme.stress: [conservative, advective]

metrics: [velocity_retention, profile_rms_deviation, near_wall_retention, noise_final,
          density_error_final, nu_eff_ratio, amplitude_final, amplitude_intercept, loop_time_s]
figures:
  profiles: {}
