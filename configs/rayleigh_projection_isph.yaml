# Rayleigh flow (Stokes' first problem), paper Sec. 3.3, with projection ISPH (a pressure
# Poisson equation per step, Cummins & Rudman 1999): circular M4 kernel at h = 1.3 dx, the
# paper's nu = 0.15 and duration t = 250, the walls of configs/rayleigh.yaml (the paper's
# normal-only walls). dt = 0.1 is under the CFL bound 0.25 h / U = 0.325 and the viscous
# bound 0.125 h^2 / nu = 1.4; it is also under the elliptic kernel's CFL bound at f = 0.6
# (0.25 beta / U = 0.158 at h = 1, 0.21 at h = 1.3), so its variants run at the same dt.
# The setting is the Taylor-Green config's (configs/taylor_green_projection_isph.yaml);
# why each choice, docs/decisions.md.
scene:
  name: rayleigh
scheme:
  name: projection_isph
  dt: 0.1
  tolerance: 1.0e-6      # relative residual of the PPE's conjugate-gradient solve
  position_update: midpoint  # PPE at x^n + dt v^n / 2, move by dt (v^n + v^(n+1)) / 2
  gradient: difference   # blind to the pressure's constant (no background force on disorder)
  shift: 2.0             # Lind et al. particle shifting, D = 2 h |v| dt (unstable without)
kernel:
  name: m4
  h: 1.3                 # 20 neighbours on the square lattice for the Laplacian (h = dx: 8)
wall_model:
  name: normal_only
viscosity:
  name: morris
  nu: 0.15
run:
  t_end: 250
