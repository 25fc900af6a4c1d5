"""Walls at the surface: ghost velocities against a linear shear, the no-slip plane of a
Rayleigh run, the wall density choice, and wall kernels along a curved wall."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.run import assemble, simulate
from sphlab.state import State

QUIET = ["run.snapshots=0", "run.figures=false"]


def _state(config, overrides=()):
    cfg = load_config(config, [*QUIET, *overrides])
    plugins = assemble(cfg)
    st = State.from_plugins(plugins, rng=np.random.default_rng(cfg.seed))
    plugins["scheme"].prepare(st)
    return plugins["scheme"], st


def _bottom(st) -> slice:
    """The Rayleigh plate's particles, from the scene's public wall groups."""
    (wall,) = [w for w in st.scene.walls if w.name == "bottom"]
    assert wall.noslip and np.all(st.p.noslip[wall.index] == 1)
    return wall.index


def _linear_shear(no_slip, h=1.0, plate=0.0, s=0.05):
    """A perfect lattice (no jitter) with u = plate + s y above the bottom plate moving at
    ``plate``: the viscous accelerations, and the bottom wall rows' velocities as seen by them."""
    scheme, st = _state("configs/rayleigh.yaml", [
        "scene.length=8", "scene.height=12", "scene.jitter=0", f"kernel.h={h}",
        f"scene.u_wall={plate if plate else 1.0}", f"wall_model.no_slip={no_slip}"])
    p, nf = st.p, st.nf
    p.vx[:nf] = plate + s * p.y[:nf]
    st.scene.set_walls(st, 0.0, 1.0)  # the plate moves (at u_wall = plate)
    assert np.all(p.vx[_bottom(st)] == (plate if plate else 1.0))
    p.vx[_bottom(st)] = plate
    ax, ay = np.zeros(nf), np.zeros(nf)
    scheme.begin_step(st, at_rest=False)  # the rows and densities of the step's viscous term
    vx, vy = st.wall_model.viscous_velocities(st)
    st.engine.viscous_acceleration(vx, vy, ax, ay)  # as PredictorCorrector.predict reads it
    return st, ax, vx


@pytest.mark.parametrize("h", [1.0, 1.3])
def test_ghost_velocities_continue_a_linear_shear_through_the_wall(h):
    """u = s y has u_yy = 0, so the viscous term must vanish next to the wall too. Ghosts
    reflect the fluid about the plate (the first wall row at y = -0.5 carries -s/2 to within
    the Shepard average's reach); walls that carry the plate's velocity drag the first layer."""
    s = 0.05
    st, ax_ghost, vx = _linear_shear("adami", h=h, s=s)
    _, ax_wall, _ = _linear_shear("wall_velocity", h=h, s=s)
    p, nf = st.p, st.nf
    row1 = (p.kind == 1) & np.isclose(p.y, -0.5)  # the first wall row, half a spacing deep
    assert row1.sum() == 8
    assert np.allclose(vx[row1], -s * 0.5, rtol=0.1)
    y = p.y[:nf]
    near, interior = y < 1.0, (y > 3.0) & (y < 9.0)  # the slip lid drags the top rows
    nu = st.viscosity.params.nu
    drag = np.abs(ax_wall[near]).mean()
    assert drag > 0.2 * nu * s  # the old wall pulls the first layer towards the plate's speed
    assert np.abs(ax_ghost[near]).mean() < 0.1 * drag
    assert np.abs(ax_ghost[interior]).max() < 1e-12  # u_yy = 0 on a perfect lattice


def test_ghosts_of_a_moving_plate_reflect_about_its_velocity():
    st, ax, vx = _linear_shear("adami", plate=0.7, s=0.0)
    bottom = _bottom(st)
    assert np.allclose(vx[bottom], 0.7)  # the fluid moves with the plate: ghosts are the plate's
    assert np.abs(ax).max() < 1e-12


def test_wall_density_summation_reads_the_wall_rows_own_pressure():
    """With the wall's own density a wall row below rho0 pulls the fluid; with the mirror a
    fluid particle at rho0 feels no wall at all."""
    forces = {}
    for mode in ("summation", "mirror"):
        scheme, st = _state("configs/rayleigh.yaml", [
            "scene.length=8", "scene.height=12", "scene.jitter=0",
            f"wall_model.wall_density={mode}"])
        p, nf = st.p, st.nf
        scheme.density(st, p.x, p.y)
        p.rho[:nf] = scheme.rho0  # the fluid exactly at its target
        p.rho[nf:] = 0.9 * scheme.rho0  # rarefied walls
        dv = np.zeros((2, nf))
        scheme.correct(st, p.x, p.y, 1.0, dv[0], dv[1])
        forces[mode] = dv
    assert np.abs(forces["mirror"]).max() == 0.0
    near_bottom = st.p.y[: st.nf] < 1.0
    assert (forces["summation"][1][near_bottom] < 0).all()  # pulled down, into the wall
    assert np.abs(forces["summation"][0]).max() < 1e-12  # normal-only: no tangential part


def test_rayleigh_no_slip_plane_sits_at_the_wall_surface():
    """Stokes' first problem with a viscosity large against the numerical one: with ghost
    velocities the fitted no-slip plane is at the surface and the two erfc readings agree;
    the old wall (its particles carry the plate's velocity) puts it half a spacing deep."""
    base = ["scene.length=8", "scene.height=24", "viscosity.nu=0.5", "run.t_end=40",
            "run.sample_every=5", "scene.fit_from=10"]
    m = simulate(load_config("configs/rayleigh.yaml", [*QUIET, *base])).metrics
    assert m["status"] == "ok", m["status_reason"]
    assert abs(m["wall_offset"]) < 0.15, m["wall_offset"]
    assert m["nu_eff_ratio"] == pytest.approx(m["nu_eff_ratio_fixed_offset"], rel=0.02)
    assert abs(m["nu_eff_ratio"] - 1) < 0.1, m["nu_eff_ratio"]
    old = simulate(load_config("configs/rayleigh.yaml", [
        *QUIET, *base, "wall_model.no_slip=wall_velocity"])).metrics
    assert old["wall_offset"] < -0.3, old["wall_offset"]


def _first_ring_density(wall_axes_along_x: bool):
    scheme, st = _state("configs/annulus_elliptic.yaml", [
        "scene.jitter=0", "orientation.name=scene", "kernel.f=0.6"])
    p, nf = st.p, st.nf
    st.orientation.update(st)
    if wall_axes_along_x:
        p.theta[nf:] = 0.0
    st.update_tensor()
    scheme.density(st, p.x, p.y)
    r = np.hypot(p.x[:nf], p.y[:nf])
    ring = np.isclose(r, st.scene.params.r_in + 0.5, atol=1e-6)
    rho = p.rho[:nf][ring]
    return (rho.max() - rho.min()) / rho.mean()


def test_annulus_wall_kernels_follow_the_wall():
    """With the walls' axes along the tangent the first fluid ring sees the same wall all round;
    with the axes along x (sphlab <= 0.2) its density varied by 13 % around the ring."""
    assert _first_ring_density(False) < 0.01
    assert _first_ring_density(True) > 0.05
