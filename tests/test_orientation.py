"""Orientation strategies against flows whose axis is known: rest, uniform flow, simple shear,
pure strain, the free vortex, and the scenes' analytic streamlines.

An axis is defined mod pi, so angles are compared as axes: |sin(theta - expected)|.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sphlab.kernels.elliptic import EllipticKernel
from sphlab.neighbors import build
from sphlab.orientation.mean_flow import MeanFlowOrientation
from sphlab.orientation.scene import SceneOrientation, axis_mod_pi
from sphlab.orientation.shear import ShearOrientation, velocity_gradient
from sphlab.orientation.velocity import VelocityOrientation
from sphlab.particles import WALL, Particles
from sphlab.registry import registry
from sphlab.scenes.annulus import Annulus
from sphlab.scenes.base import Scene
from sphlab.scenes.rayleigh import Rayleigh

KERNEL = EllipticKernel(EllipticKernel.Params(f=0.6))


def axis_error(theta, expected):
    return np.abs(np.sin(np.asarray(theta) - expected))


def patch(rng, n=14, jitter=0.25, centre=(0.0, 0.0)):
    g = np.arange(n) - (n - 1) / 2
    X, Y = np.meshgrid(g, g, indexing="ij")
    x = X.ravel() + rng.uniform(-jitter, jitter, n * n) + centre[0]
    y = Y.ravel() + rng.uniform(-jitter, jitter, n * n) + centre[1]
    return x, y


def state(x, y, vx, vy, theta=None, nf=None, kind=None, noslip=None, scene=None):
    n = x.size
    p = Particles.allocate(n)
    p.x[:], p.y[:], p.vx[:], p.vy[:] = x, y, vx, vy
    p.rho[:] = 1.0
    if theta is not None:
        p.theta[:] = theta
    if kind is not None:
        p.kind[:], p.noslip[:] = kind, noslip
    period = np.zeros(2)
    scene = scene or SimpleNamespace(reference_speed=lambda: 1.0)  # U = 1, as in every scene
    return SimpleNamespace(p=p, nf=n if nf is None else nf, kernel=KERNEL, scene=scene,
                           period=period, nl=build(x, y, np.zeros(2), period, KERNEL.radius),
                           t=0.0)


def strategy(cls, **params):
    """A strategy without the turn limit unless asked: each update goes straight to its axis."""
    params.setdefault("max_turn_deg", None)
    return cls(cls.Params(**params))


FLOW_STRATEGIES = [VelocityOrientation, MeanFlowOrientation, ShearOrientation]


def test_registered():
    reg = registry("orientation")
    assert {"fixed", "velocity", "mean_flow", "scene", "shear"} <= set(reg.names())
    assert reg.get("mean_flow") is MeanFlowOrientation


# ---------------------------------------------------------------------------------------------
# At rest


@pytest.mark.parametrize("cls", FLOW_STRATEGIES)
def test_at_rest_keeps_the_previous_axis(cls):
    rng = np.random.default_rng(0)
    x, y = patch(rng)
    theta0 = rng.uniform(-np.pi, np.pi, x.size)
    st = state(x, y, np.zeros(x.size), np.zeros(x.size), theta0.copy())
    strategy(cls).update(st)
    assert axis_error(st.p.theta, theta0).max() < 1e-12
    assert np.all(np.abs(st.p.theta) <= np.pi / 2 + 1e-15)  # stored mod pi


@pytest.mark.parametrize("cls", FLOW_STRATEGIES)
def test_at_rest_takes_the_rest_angle(cls):
    rng = np.random.default_rng(1)
    x, y = patch(rng)
    st = state(x, y, np.zeros(x.size), np.zeros(x.size), rng.uniform(-3, 3, x.size))
    strategy(cls, rest_angle_deg=30.0).update(st)
    assert np.allclose(st.p.theta, math.radians(30.0), atol=1e-12)


def test_fixed_and_scene_ignore_the_velocity():
    rng = np.random.default_rng(2)
    x, y = patch(rng, centre=(0.0, 20.0))
    for v in (0.0, 1.0):
        st = state(x, y, np.full(x.size, v), np.full(x.size, -v), scene=Rayleigh())
        registry("orientation").get("fixed")(registry("orientation").get("fixed").Params(
            angle_deg=20.0)).update(st)
        assert np.allclose(st.p.theta, math.radians(20.0))
        SceneOrientation().update(st)
        assert np.all(st.p.theta == 0.0)  # channels: streamlines along x


def test_rayleigh_relaxation_at_rest_leaves_the_axes_along_x():
    """The Rayleigh fluid starts at rest: during the relaxation every strategy keeps theta = 0."""
    from sphlab.config import load_config
    from sphlab.run import assemble
    from sphlab.state import State

    for name in ("velocity", "mean_flow", "shear"):
        cfg = load_config("configs/rayleigh_elliptic.yaml", [
            "scene.length=8", "scene.height=8", f"orientation.name={name}"])
        pl = assemble(cfg)
        st = State.from_plugins(pl, rng=np.random.default_rng(0))
        nf = st.nf
        pl["scheme"].prepare(st)
        pl["scheme"].relax(st, 5)
        assert np.all(st.p.theta[:nf] == 0.0), name


# ---------------------------------------------------------------------------------------------
# Uniform flow


@pytest.mark.parametrize("phi", [0.0, 0.5, 2.4, -1.2, math.pi / 2])
@pytest.mark.parametrize("cls", [VelocityOrientation, MeanFlowOrientation])
def test_uniform_flow_gives_its_direction(cls, phi):
    rng = np.random.default_rng(3)
    x, y = patch(rng)
    for sign in (1.0, -1.0):  # the axis of a flow and of its reverse are one
        vx, vy = np.full(x.size, sign * math.cos(phi)), np.full(x.size, sign * math.sin(phi))
        st = state(x, y, vx, vy, rng.uniform(-3, 3, x.size))
        strategy(cls, rest_speed=0.01).update(st)
        # the rest blend (eps = 0.01 against |v| = 1) moves the axis by at most eps^2 / 2
        assert axis_error(st.p.theta, phi).max() < 1e-4


def test_uniform_flow_has_no_shear():
    rng = np.random.default_rng(4)
    x, y = patch(rng)
    st = state(x, y, np.full(x.size, 0.6), np.full(x.size, 0.8), np.zeros(x.size))
    strategy(ShearOrientation, rest_angle_deg=-40.0).update(st)
    assert np.allclose(st.p.theta, math.radians(-40.0), atol=1e-9)


def test_mean_flow_averages_out_particle_noise():
    rng = np.random.default_rng(5)
    x, y = patch(rng, n=20)
    phi = 0.7
    vx = math.cos(phi) + rng.normal(0, 0.4, x.size)
    vy = math.sin(phi) + rng.normal(0, 0.4, x.size)
    errs = {}
    for cls in (VelocityOrientation, MeanFlowOrientation):
        st = state(x, y, vx, vy)
        strategy(cls, rest_speed=0.01).update(st)
        errs[cls.name] = np.sqrt(np.mean(axis_error(st.p.theta, phi) ** 2))
    assert errs["mean_flow"] < 0.65 * errs["velocity"], errs  # ~ 1 / sqrt(effective neighbours)


def test_mean_flow_sees_no_slip_walls_only():
    """Fluid at rest above a wall moving along x: the no-slip wall's velocity turns the
    near-wall axes to x; a slip wall (at rest in the viscous sense) does not count."""
    rng = np.random.default_rng(6)
    fx, fy = patch(rng, n=8, centre=(0.0, 5.0))
    wx, wy = np.meshgrid(np.arange(-6.0, 6.5), [0.5, -0.5], indexing="ij")
    x, y = np.r_[fx, wx.ravel()], np.r_[fy, wy.ravel()]
    nf, nw = fx.size, wx.size
    vx = np.r_[np.zeros(nf), np.ones(nw)]
    kind = np.r_[np.zeros(nf, np.int8), np.full(nw, WALL, np.int8)]
    near = fy < 1.5
    for noslip, expect in ((1, 0.0), (0, math.pi / 2)):
        st = state(x, y, vx, np.zeros(x.size), nf=nf, kind=kind,
                   noslip=np.r_[np.zeros(nf, np.int8), np.full(nw, noslip, np.int8)])
        strategy(MeanFlowOrientation, rest_angle_deg=90.0, rest_speed=1e-4).update(st)
        assert axis_error(st.p.theta[:nf][near], expect).max() < 1e-3
        assert axis_error(st.p.theta[:nf][fy > 4.5], math.pi / 2).max() < 1e-12


# ---------------------------------------------------------------------------------------------
# The turn limit


def test_defaults_limit_the_turn_and_rest_below_a_tenth_of_U():
    for cls in FLOW_STRATEGIES:
        prm = cls.Params()
        assert prm.max_turn_deg == 1.0 and prm.rest_angle_deg is None
    assert VelocityOrientation.Params().rest_speed == MeanFlowOrientation.Params().rest_speed == 0.1
    assert ShearOrientation.Params().rest_rate == 0.1


@pytest.mark.parametrize("cls", [VelocityOrientation, MeanFlowOrientation])
def test_axes_turn_at_most_max_turn_a_step(cls):
    rng = np.random.default_rng(9)
    x, y = patch(rng)
    phi = math.radians(30.0)
    st = state(x, y, np.full(x.size, math.cos(phi)), np.full(x.size, math.sin(phi)),
               np.zeros(x.size))
    s = strategy(cls, max_turn_deg=1.0, rest_speed=1e-6)
    s.update(st)
    assert np.allclose(st.p.theta, math.radians(1.0), atol=1e-12)
    for _ in range(35):
        s.update(st)
    assert axis_error(st.p.theta, phi).max() < 1e-9  # arrived, and stays


def test_turn_goes_the_shorter_way_round_mod_pi():
    """From 89 degrees to a flow along -89 (the same axis as 91): through 90, not back across 0."""
    x, y = np.array([0.0]), np.array([0.0])
    phi = math.radians(-89.0)
    st = state(x, y, np.array([math.cos(phi)]), np.array([math.sin(phi)]),
               np.array([math.radians(89.0)]))
    s = strategy(VelocityOrientation, max_turn_deg=1.0, rest_speed=1e-6)
    s.update(st)
    assert axis_error(st.p.theta, math.pi / 2).max() < 1e-12
    assert abs(st.p.theta[0]) <= math.pi / 2 + 1e-15
    s.update(st)
    assert axis_error(st.p.theta, phi).max() < 1e-12


def test_at_rest_the_axis_turns_to_the_rest_angle_at_the_limit():
    rng = np.random.default_rng(10)
    x, y = patch(rng, n=6)
    st = state(x, y, np.zeros(x.size), np.zeros(x.size), np.zeros(x.size))
    s = strategy(ShearOrientation, rest_angle_deg=-5.0, max_turn_deg=2.0)
    s.update(st)
    assert np.allclose(st.p.theta, math.radians(-2.0), atol=1e-12)
    s.update(st)
    s.update(st)
    assert np.allclose(st.p.theta, math.radians(-5.0), atol=1e-12)


# ---------------------------------------------------------------------------------------------
# Velocity gradients


def linear_flow(L, phi=0.0, n=14, seed=7):
    rng = np.random.default_rng(seed)
    x, y = patch(rng, n=n)
    vx = L[0][0] * x + L[0][1] * y
    vy = L[1][0] * x + L[1][1] * y
    return x, y, vx, vy


def rotate_tensor(L, phi):
    R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    return R @ np.asarray(L) @ R.T


def test_velocity_gradient_is_exact_for_linear_fields():
    L = np.array([[0.3, -0.7], [0.2, -0.1]])
    x, y, vx, vy = linear_flow(L)
    st = state(x, y, vx, vy)
    p = st.p
    for a in range(0, x.size, 7):  # interior and edge particles alike (renormalised)
        got = velocity_gradient(a, p.x, p.y, p.vx, p.vy, p.m, p.rho, p.kind, p.noslip,
                                st.nl.table, st.nl.counts, st.period, 2.0 / (2.0 * 1.0))
        assert np.allclose(np.array(got).reshape(2, 2), L, atol=1e-10)


@pytest.mark.parametrize("gamma", [0.5, -0.5, 0.02])
@pytest.mark.parametrize("phi", [0.0, 0.9, -2.2])
def test_simple_shear_slip_axis_is_the_flow_direction(gamma, phi):
    """u = gamma (n . r) t, t at angle phi: slip gives phi for either sign of gamma, also on the
    line n . r = 0 where the velocity vanishes and changes sign."""
    L = rotate_tensor([[0.0, gamma], [0.0, 0.0]], phi)
    x, y, vx, vy = linear_flow(L)
    st = state(x, y, vx, vy, np.full(x.size, 1.0))
    strategy(ShearOrientation, rest_rate=0.01).update(st)
    # the blend with the rest axis turns it by at most asin((rest_rate / (h gamma))^2) / 2
    bound = math.sin(0.5 * math.asin((0.01 / gamma) ** 2))
    assert axis_error(st.p.theta, phi).max() < bound + 1e-9
    ut = vx * math.cos(phi) + vy * math.sin(phi)
    assert ut.min() < 0 < ut.max()  # the flow runs both ways through the set


@pytest.mark.parametrize("gamma", [0.5, -0.5])
def test_simple_shear_stretch_axis_is_at_45_degrees(gamma):
    x, y, vx, vy = linear_flow([[0.0, gamma], [0.0, 0.0]])
    st = state(x, y, vx, vy)
    strategy(ShearOrientation, axis="stretch", rest_rate=0.01).update(st)
    assert axis_error(st.p.theta, math.copysign(math.pi / 4, gamma)).max() < 1e-3


def test_irrotational_strain_has_no_slip_direction():
    """v = k (y, x): L L^T = k^2 I, so slip keeps the rest axis; stretch is at 45 degrees."""
    x, y, vx, vy = linear_flow([[0.0, 0.3], [0.3, 0.0]])
    st = state(x, y, vx, vy)
    strategy(ShearOrientation, rest_angle_deg=-10.0).update(st)
    assert axis_error(st.p.theta, math.radians(-10.0)).max() < 1e-6
    strategy(ShearOrientation, axis="stretch", rest_rate=0.01).update(st)
    assert axis_error(st.p.theta, math.pi / 4).max() < 5e-4  # rest blend: (0.01 / 0.6)^2 / 2


# ---------------------------------------------------------------------------------------------
# Scenes


def annulus_state():
    scene = Annulus()
    p, nf, _ = scene.build(KERNEL, np.random.default_rng(8))
    scene.initial_velocity(p, nf)
    st = state(p.x, p.y, p.vx, p.vy, nf=nf, kind=p.kind, noslip=p.noslip, scene=scene)
    return st, np.arctan2(p.y[:nf], p.x[:nf]) + math.pi / 2


def test_scene_strategy_is_azimuthal_in_the_annulus():
    st, azimuth = annulus_state()
    SceneOrientation().update(st)
    assert axis_error(st.p.theta[: st.nf], azimuth).max() < 1e-12
    assert np.all(np.abs(st.p.theta) <= np.pi / 2 + 1e-15)


@pytest.mark.parametrize("cls,tol", [(VelocityOrientation, 1e-9), (MeanFlowOrientation, 0.03)])
def test_flow_strategies_follow_the_free_vortex(cls, tol):
    st, azimuth = annulus_state()
    strategy(cls, rest_speed=1e-6).update(st)
    assert axis_error(st.p.theta[: st.nf], azimuth).max() < tol


def test_a_scene_without_streamlines_says_so():
    class Box(Scene):
        name = "box_without_streamlines"

    st = state(np.zeros(3), np.arange(3.0), np.zeros(3), np.zeros(3), scene=Box())
    with pytest.raises(NotImplementedError, match="no analytic streamline"):
        SceneOrientation().update(st)
    # and a config pairing them is refused up front, while the paper's scenes pass
    (problem,) = SceneOrientation().check({"scene": Box()})
    assert problem.startswith("orientation.name: 'scene'") and "box_without_streamlines" in problem
    assert SceneOrientation().check({"scene": Annulus()}) == []
    assert SceneOrientation().check({"scene": Rayleigh()}) == []


def test_axis_mod_pi():
    t = np.array([0.0, math.pi, -math.pi / 2, 3 * math.pi / 4, 7.0])
    got = axis_mod_pi(t)
    assert np.all((got > -math.pi / 2 - 1e-15) & (got <= math.pi / 2 + 1e-15))
    assert axis_error(got, t).max() < 1e-12


@pytest.mark.parametrize("cls", [VelocityOrientation, MeanFlowOrientation])
def test_rest_speed_follows_a_decaying_flow_when_asked(cls):
    """A uniform flow along y at 0.05 U: below rest_speed 0.1 in units of U the axes rest (at
    0, along x); in units of the current rms speed the same flow is fast, and they follow it."""
    rng = np.random.default_rng(0)
    g = np.arange(10) + 0.5
    X, Y = np.meshgrid(g, g, indexing="ij")
    x, y = X.ravel() + rng.uniform(-0.1, 0.1, 100), Y.ravel() + rng.uniform(-0.1, 0.1, 100)
    slow = 0.05 * np.ones(100)
    for of, expect in (("reference", 0.0), ("current", 0.5 * np.pi)):
        st = state(x, y, 0.0 * slow, slow)
        st.p.m[:] = 1.0
        strategy(cls, rest_speed_of=of, max_turn_deg=None).update(st)
        assert np.allclose(np.abs(np.sin(st.p.theta - expect)), 0.0, atol=1e-9), of
