"""The wall's normal at a fluid particle's foot point (sphlab.walls.surface): exact for circular
walls against the analytic radial normal, the particle's own on flat walls, and, in the
annulus, fluid-wall forces without torque and a rotating flow that slides along the walls
without compressing at them."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.run import assemble
from sphlab.state import State
from sphlab.walls.surface import wall_normal

QUIET = ["run.snapshots=0", "run.figures=false"]


@pytest.mark.parametrize("outer", [False, True])
def test_foot_normal_of_a_circular_wall_is_radial_at_the_fluid_particle(outer):
    rng = np.random.default_rng(3)
    R, n = 30.0, 400
    phi = rng.uniform(0, 2 * np.pi, n)
    rb = R + (rng.uniform(0.0, 2.0, n) if outer else -rng.uniform(0.0, 2.0, n))  # any row
    bx, by = rb * np.cos(phi), rb * np.sin(phi)
    sign = -1.0 if outer else 1.0  # into the fluid: inwards at the outer wall
    nx, ny, curv = sign * bx / rb, sign * by / rb, -sign / rb
    ra = R - sign * rng.uniform(0.2, 2.5, n)  # fluid particles within a support of the wall
    pa = phi + rng.uniform(-0.1, 0.1, n)
    ax, ay = ra * np.cos(pa), ra * np.sin(pa)
    for b in range(n):
        ux, uy = wall_normal(nx, ny, curv, b, ax[b] - bx[b], ay[b] - by[b])
        exact = sign * np.array([ax[b], ay[b]]) / np.hypot(ax[b], ay[b])
        assert np.allclose([ux, uy], exact, rtol=0, atol=1e-13), b
        assert np.hypot(nx[b] - ux, ny[b] - uy) > 0 or pa[b] == phi[b]  # not b's own normal


def test_flat_wall_normal_is_the_wall_particles_own_to_the_bit():
    nx, ny, curv = np.array([0.6, 0.0]), np.array([0.8, -1.0]), np.zeros(2)
    for b in range(2):
        assert wall_normal(nx, ny, curv, b, 0.37, -1.9) == (nx[b], ny[b])


def _annulus(config, normal, overrides=()):
    cfg = load_config(config, [*QUIET, f"wall_model.normal={normal}", *overrides])
    plugins = assemble(cfg)
    st = State.from_plugins(plugins, rng=np.random.default_rng(cfg.seed))
    plugins["scheme"].prepare(st)
    st.orientation.update(st)
    st.update_tensor()
    return st


def _relative_torques(st, fx, fy):
    """Each fluid particle's torque about the centre over |r| |F| (0 where nothing pushes)."""
    x, y = st.p.x[: st.nf], st.p.y[: st.nf]
    lever = np.hypot(x, y) * np.hypot(fx, fy)
    return np.abs(x * fy - y * fx) / np.where(lever > 0, lever, 1.0)


@pytest.mark.parametrize("normal", ["foot", "particle"])
def test_fluid_wall_corrector_forces_in_the_annulus_have_no_torque(normal):
    """Only the walls push (pt zero on the fluid, random on the wall particles, which enter with
    their own value): with the foot normal each force on a fluid particle passes through the
    centre, so its torque is round-off; with the wall particles' normals it is not (the sum over
    the fluid cancels to 1.6e-5 of sum |r| |F| here; the largest particle's is 9e-3). Both
    corrector paths (one kernel evaluation, stored gradients) give the same forces."""
    st = _annulus("configs/annulus_elliptic.yaml", normal, ["orientation.name=scene"])
    p, nf = st.p, st.nf
    rng = np.random.default_rng(1)
    pt = np.zeros(len(p))
    pt[nf:] = rng.uniform(0.5, 1.5, len(p) - nf)
    fx, fy = np.zeros(nf), np.zeros(nf)
    rows, props = st.nl.rows, st.props
    st.passes.pressure_pass(st.kern, rows, p.x, p.y, st.period, props, pt, nf, 1.0, True,
                            st.wall_prm, fx, fy)
    assert np.count_nonzero(fx) > 100  # the walls did push
    tau = _relative_torques(st, fx, fy).max()
    if normal == "foot":
        assert tau < 1e-12, tau
    else:
        assert tau > 1e-3, tau
    width = rows.table.shape[1]
    pgx, pgy, rho = np.zeros((len(p), width)), np.zeros((len(p), width)), np.zeros(len(p))
    st.passes.density_gradient_pass(st.kernel.shape(0.0), st.kern, rows, p.x, p.y, st.period,
                                    p.m, len(p), rho, pgx, pgy)
    sx, sy = np.zeros(nf), np.zeros(nf)
    st.passes.stored_pressure_pass(rows, p.x, p.y, st.period, props, pt, nf, 1.0, True,
                                   st.wall_prm, pgx, pgy, sx, sy)
    assert np.allclose(sx, fx, rtol=1e-12, atol=1e-14) and np.allclose(sy, fy, rtol=1e-12,
                                                                         atol=1e-14)


@pytest.mark.parametrize("normal", ["foot", "particle"])
def test_rigid_rotation_slides_along_curved_slip_walls_without_compressing(normal):
    """Continuity, d rho/dt = sum m (v_a - v_b) . grad W: a rigid rotation of the fluid (walls
    at rest) has no divergence. Fluid pairs (circular kernel: grad W along r_ab) give none;
    wall pairs give none when the gradient is projected on the normal at a's foot, which is
    perpendicular to a's velocity (8e-17 of |v| / h here), and do with the wall particles'
    normals (2e-4)."""
    st = _annulus("configs/annulus.yaml", normal)
    p, nf = st.p, st.nf
    vx, vy = np.zeros(len(p)), np.zeros(len(p))
    vx[:nf], vy[:nf] = -0.03 * p.y[:nf], 0.03 * p.x[:nf]
    drho = np.zeros(nf)
    st.passes.continuity_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, vx, vy,
                              p.rho, nf, 0.0, 0.01, st.wall_prm, drho)
    worst = np.abs(drho).max() / (0.03 * 40.0)  # against |v| / h at the outer wall
    if normal == "foot":
        assert worst < 1e-12, worst
    else:
        assert worst > 1e-4, worst
