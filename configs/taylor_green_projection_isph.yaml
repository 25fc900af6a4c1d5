# The Taylor-Green vortex (configs/taylor_green.yaml) with projection ISPH: circular M4
# kernel at h = 1.3 dx, Re = U L / nu = 100 at 50 x 50 particles, t = 250 (five eddy
# turnovers L / U), from the scene's glass start. dt = 0.1 is under the CFL bound
# 0.25 h / U = 0.325 and the viscous bound 0.125 h^2 / nu = 0.42. The pressure is solved
# each step from the velocity, so no initial pressure field is needed and there is no
# acoustic start-up; in the periodic box it is defined up to a constant (zero fluid mean),
# which the difference gradient does not see. The setting is the Rayleigh config's
# (configs/rayleigh_projection_isph.yaml); why each choice, docs/decisions.md.
scene:
  name: taylor_green
scheme:
  name: projection_isph
  dt: 0.1
  position_update: midpoint  # PPE at x^n + dt v^n / 2, move by dt (v^n + v^(n+1)) / 2
  gradient: difference  # blind to the pressure's constant: no background force on disorder
  background: 0.0       # (the symmetric gradient needs >= 0.5 here, and reads it as viscosity)
  shift: 2.0            # Lind et al. particle shifting, D = 2 h |v| dt: the only regulariser
kernel:
  name: m4
  h: 1.3                # 20 neighbours on the square lattice for the Laplacian (h = dx: 8)
viscosity:
  name: morris
  nu: 0.5
run:
  monitor:
    # The profile is a projection on the mode; while a square lattice reorganises under the
    # first strain (t ~ 3-6) its bin-to-bin noise reaches 0.05-0.1 U in every scheme, and the
    # runs then decay smoothly. The channels' 0.05 would end them there; noise_final and the
    # decay fit's residual say whether a run stays noisy.
    max_noise: 0.15
