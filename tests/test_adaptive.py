"""Per-particle flattening and the ``adaptive`` strategy (axes along the mean flow, each kernel
as flat as its mean speed says), against brute force and flows whose answer is known."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from sphlab.kernels.elliptic import EllipticKernel
from sphlab.kernels.m4 import M4Kernel, m4_shape
from sphlab.orientation.adaptive import AdaptiveOrientation
from sphlab.orientation.mean_flow import MeanFlowOrientation
from sphlab.orientation.velocity import VelocityOrientation
from sphlab.registry import registry
from sphlab.state import State
from tests.test_orientation import KERNEL, axis_error, patch, state as bare_state
from tests.test_scheme_physics import PeriodicBox


@pytest.mark.parametrize("rule", ["sqrt", "linear"])
def test_axes_of_spans_circular_to_the_configured_ellipse_at_constant_area(rule):
    k = EllipticKernel(EllipticKernel.Params(f=0.6, h=1.3, axes_rule=rule))
    frac = np.linspace(0, 1, 11)
    a, b = k.axes_of(frac)
    assert a[0] == pytest.approx(1.3) and b[0] == pytest.approx(1.3)
    assert (a[-1], b[-1]) == pytest.approx(k.axes())
    assert a * b == pytest.approx(np.full(11, 1.3 ** 2))
    assert (np.diff(a) > 0).all() and (np.diff(b) < 0).all()
    # a fraction is the paper's rule at f * fraction
    half = EllipticKernel(EllipticKernel.Params(f=0.3, h=1.3, axes_rule=rule)).axes()
    assert (a[5], b[5]) == pytest.approx(half)


def test_default_axes_of_keeps_the_area_for_plugin_kernels():
    k = M4Kernel()  # circular: every fraction is the same circle
    a, b = k.axes_of(np.array([0.0, 0.5, 1.0]))
    assert a == pytest.approx([1, 1, 1]) and b == pytest.approx([1, 1, 1])

    class Stretched(M4Kernel):  # a plugin kernel with its own axes and no axes_of of its own
        def axes(self):
            return 2.0, 0.5

    a, b = Stretched().axes_of(np.array([0.0, 0.5, 1.0]))
    # circular of the same area at 0, the kernel's axes at 1, log-midway (a / b = 2) at 0.5
    assert a * b == pytest.approx([1.0, 1.0, 1.0])
    assert a == pytest.approx([1.0, np.sqrt(2.0), 2.0]) and b == pytest.approx([1.0, np.sqrt(0.5), 0.5])


def brute_density(st):
    """rho_a = sum_b m_b (W(r; G_a) + W(r; G_b)) / 2 over all pairs, minimum image."""
    p = st.p
    g00, g01, g10, g11 = st.g
    rx = p.x[:, None] - p.x[None, :]
    ry = p.y[:, None] - p.y[None, :]
    for d, L in ((rx, st.period[0]), (ry, st.period[1])):
        d -= L * np.rint(d / L)

    def w(i_axis):
        sl = (slice(None), None) if i_axis == 0 else (None, slice(None))
        u = g00[sl] * rx + g01[sl] * ry
        v = g10[sl] * rx + g11[sl] * ry
        return st.sdet[sl] * np.vectorize(m4_shape)(np.sqrt(u * u + v * v))

    return (0.5 * (w(0) + w(1)) * p.m[None, :]).sum(axis=1)


def test_density_with_per_particle_flattening_matches_brute_force():
    kcls = registry("kernel").get("elliptic")
    regs = {f: registry(f) for f in ("wall_model", "viscosity", "orientation", "scheme")}
    scheme = regs["scheme"].get("density_homogenization")()
    st = State.from_plugins(dict(scene=PeriodicBox(), kernel=kcls(kcls.Params(f=0.6)),
                                 scheme=scheme, viscosity=regs["viscosity"].get("none")(),
                                 wall_model=regs["wall_model"].get("normal_only")(),
                                 orientation=regs["orientation"].get("fixed")()))
    rng = np.random.default_rng(4)
    st.p.theta[:] = rng.uniform(-np.pi, np.pi, len(st.p))
    st.flatten()[:] = rng.uniform(0, 1, len(st.p))
    st.update_tensor()
    a, b = st.kernel.axes_of(st.flattening)
    assert np.unique(np.round(a, 6)).size > 100  # not vacuous: every kernel its own shape
    p = st.p
    st.passes.density_pass(st.kernel.shape(0.0), st.kern, st.nl.rows, p.x, p.y, st.period,
                           p.m, len(p), p.rho)
    assert p.rho == pytest.approx(brute_density(st), rel=1e-12)


def adaptive_state(vx, vy, rng):
    x, y = patch(rng)
    st = bare_state(x, y, vx(x, y), vy(x, y))
    frac = np.ones(x.size)
    st.flatten = lambda: frac
    return st, frac


def test_at_rest_every_kernel_is_circular_and_in_a_uniform_flow_flat_along_it():
    rng = np.random.default_rng(1)
    strat = AdaptiveOrientation(AdaptiveOrientation.Params(flatten_by_speed=True))
    st, frac = adaptive_state(lambda x, y: 0 * x, lambda x, y: 0 * x, rng)
    strat.initialize(st)
    assert frac == pytest.approx(0.0)
    phi = 0.7
    st, frac = adaptive_state(lambda x, y: np.cos(phi) + 0 * x, lambda x, y: np.sin(phi) + 0 * y,
                              rng)
    strat.initialize(st)
    # rms speed U, eps = 0.1 U: s = 1 / (1 + 0.01)
    assert frac == pytest.approx(1 / 1.01)
    # the axis is the flow's blended with the previous one (0) at eps^2 / U^2 = 0.01
    expected = 0.5 * np.arctan2(np.sin(2 * phi), np.cos(2 * phi) + 0.01)
    assert axis_error(st.p.theta, expected).max() < 1e-9


def test_flattening_follows_the_local_speed_and_changes_slowly():
    """A shear flow u = y (zero on the centre line): circular where the flow stops, flat where
    it is fast, and each update moves a fraction by at most max_flatten_step."""
    rng = np.random.default_rng(2)
    # the global rest speed alone (a shear's own velocity spread would raise the local one,
    # which the tests at the end of this file check)
    strat = AdaptiveOrientation(AdaptiveOrientation.Params(
        max_flatten_step=0.05, flatten_by_speed=True, smoothing_passes=1, noise_rest=0.0))
    st, frac = adaptive_state(lambda x, y: y, lambda x, y: 0 * x, rng)
    strat.initialize(st)
    y = st.p.y
    # eps = 0.1 x the rms speed (~4 here): s ~ 0.99 at |u| > 4, below 0.7 at |u| < 0.5
    slow, fast = np.abs(y) < 0.5, np.abs(y) > 4
    assert frac[slow].max() < 0.7 and frac[fast].min() > 0.95
    order = np.argsort(np.abs(y))
    assert np.corrcoef(np.arange(y.size), np.argsort(np.argsort(frac[order])))[0, 1] > 0.9
    st.p.vx[:] = 0.0
    before = frac.copy()
    strat.update(st)
    assert np.abs(frac - before).max() == pytest.approx(0.05)
    assert (frac <= before + 1e-15).all()


def test_dead_band_keeps_a_straight_noisy_flow_on_one_axis_and_follows_a_real_turn():
    """Along x with velocity noise of 0.03 U (the corrector's), no axis leaves 0: every G
    stays the same, as with the fixed axis. A flow turned by 30 degrees is followed, the
    axis lagging by the dead band."""
    rng = np.random.default_rng(3)
    strat = AdaptiveOrientation()  # turn limit 1 degree a step, dead band 6 degrees
    st, _ = adaptive_state(lambda x, y: 1.0 + 0.03 * rng.standard_normal(x.size),
                           lambda x, y: 0.03 * rng.standard_normal(x.size), rng)
    st.p.theta[:] = 0.0
    for _ in range(20):
        st.p.vx[:] = 1.0 + 0.03 * rng.standard_normal(st.p.vx.size)
        st.p.vy[:] = 0.03 * rng.standard_normal(st.p.vy.size)
        strat.update(st)
    assert (st.p.theta == 0.0).all()
    phi = np.radians(30)
    st.p.vx[:], st.p.vy[:] = np.cos(phi), np.sin(phi)
    for _ in range(40):
        strat.update(st)
    # behind by the band, plus at most eps^2 / (2 U^2) = 0.29 degrees from the rest blend
    lag = np.degrees(phi - st.p.theta)
    assert (lag >= 6.0).all() and (lag < 6.3).all()


@pytest.mark.parametrize("cls", [VelocityOrientation, MeanFlowOrientation, AdaptiveOrientation])
def test_a_fluid_exactly_at_rest_keeps_its_axes_when_the_rest_speed_is_its_own(cls):
    """rest_speed_of: current, fluid at rest (the relaxation zeroes the velocities every
    step): the rest speed is zero too, there is no direction at all, and the axes stay. They
    used to turn towards x (atan2(0, 0) = 0) by max_turn a step: the annulus relaxed with
    the axes the flow had set turned to x, and adaptive ran away at t = 42 once the flow came."""
    rng = np.random.default_rng(4)
    x, y = patch(rng)
    theta0 = rng.uniform(-np.pi / 2, np.pi / 2, x.size)
    st = bare_state(x, y, np.zeros(x.size), np.zeros(x.size), theta0.copy())
    cls(cls.Params(rest_speed_of="current", max_turn_deg=1.0)).update(st)
    assert axis_error(st.p.theta, theta0).max() < 1e-12


# ---------------------------------------------------------------------------------------------
# Turning with the streamline, and the local rest speed (issue 14's flow-agnostic strategy)

def _turned(strat, vx, vy, theta0, dt, n=24, jitter=0.0, rng=None):
    """The axes after one update a time dt after the first, on an n x n patch (lattice)."""
    x, y = patch(rng or np.random.default_rng(0), n=n, jitter=jitter)
    st = bare_state(x, y, vx(x, y), vy(x, y), theta0(x, y))
    strat.update(st)  # the first update: no elapsed time, no turn
    st.t = dt
    strat.update(st)
    interior = np.hypot(x, y) < 0.5 * (n - 1) - 2 * KERNEL.support  # full neighbourhoods
    return st.p.theta, x, y, interior


# no noise or speed scale in these flows: the rate's own law, eps -> 0
EXACT = dict(noise_rest=0.0, rest_speed=1e-9, rest_speed_of="reference", smoothing_passes=1)


def test_axes_turn_with_a_rigid_rotation_at_its_angular_velocity():
    """v = omega (-y, x): every streamline is a circle run at omega, so its turning rate
    kappa |u| is omega everywhere. On a lattice the mean velocity of a linear field and its
    renormalised gradient are exact inside the patch: each axis along its streamline turns by
    omega dt (inside the band, so the band adds nothing)."""
    omega, dt = 0.05, 0.25
    strat = AdaptiveOrientation(AdaptiveOrientation.Params(**EXACT))
    theta, x, y, inner = _turned(strat, lambda x, y: -omega * y, lambda x, y: omega * x,
                                 lambda x, y: np.arctan2(y, x) + np.pi / 2, dt)
    expected = np.arctan2(y, x) + np.pi / 2 + omega * dt
    assert inner.sum() > 50
    assert axis_error(theta[inner], expected[inner]).max() < 1e-9


def test_axes_turn_with_a_free_vortex_at_its_orbit_rate():
    """v = Gamma / r along e_theta (the annulus's flow): turning rate |v| / r, to the
    nonlinear field's discretisation error (measured 2e-5 of the rate at r = 29-51)."""
    gamma, dt = 2.0, 0.25
    strat = AdaptiveOrientation(AdaptiveOrientation.Params(**EXACT))
    centre = (-40.0, 0.0)  # the patch sits at r = 29-51 from the vortex's axis

    def vel(x, y, comp):
        rx, ry = x - centre[0], y - centre[1]
        r2 = rx * rx + ry * ry
        return (-ry if comp == 0 else rx) * gamma / r2

    phi = lambda x, y: np.arctan2(y - centre[1], x - centre[0]) + np.pi / 2
    theta, x, y, inner = _turned(strat, lambda x, y: vel(x, y, 0), lambda x, y: vel(x, y, 1),
                                 phi, dt)
    r = np.hypot(x - centre[0], y - centre[1])
    turn = theta - phi(x, y)
    turn -= np.pi * np.round(turn / np.pi)  # an axis is defined mod pi
    assert np.abs(turn[inner] / (gamma / r[inner] ** 2 * dt) - 1.0).max() < 1e-3


def test_a_sheared_straight_flow_does_not_turn_its_axes():
    """u = gamma y: straight streamlines, turning rate zero whatever the shear (a material
    line along an axis at 3 degrees would turn at -gamma sin^2(3 deg), 7e-5 rad here)."""
    strat = AdaptiveOrientation(AdaptiveOrientation.Params(**EXACT))
    theta, x, y, inner = _turned(strat, lambda x, y: 0.1 * y + 1.0, lambda x, y: 0 * x,
                                 lambda x, y: np.radians(3.0) + 0 * x, 0.25)
    assert axis_error(theta[inner], np.radians(3.0)).max() < 1e-12


def brute_variance(st, radius):
    """<|v - v_bar|^2> with mean_flow's weights: Shepard over a and its fluid neighbours."""
    p = st.p
    rx = p.x[:, None] - p.x[None, :]
    ry = p.y[:, None] - p.y[None, :]
    w = (p.m / p.rho)[None, :] * np.vectorize(m4_shape)(2.0 / radius * np.hypot(rx, ry))
    w /= w.sum(axis=1, keepdims=True)
    ux, uy = w @ p.vx, w @ p.vy
    return w @ (p.vx ** 2 + p.vy ** 2) - ux ** 2 - uy ** 2


def test_local_velocity_variance_matches_brute_force_and_vanishes_in_a_uniform_flow():
    from sphlab.orientation.adaptive import local_variance
    rng = np.random.default_rng(5)
    x, y = patch(rng)
    st = bare_state(x, y, 1.0 + 0.03 * rng.standard_normal(x.size),
                    0.03 * rng.standard_normal(x.size))
    got = local_variance(st)
    ref = brute_variance(st, KERNEL.support * KERNEL.params.h)
    assert got == pytest.approx(ref, rel=1e-9, abs=1e-15)
    assert np.median(got) > 1e-3  # noise of 0.03 a component: ~2 x 0.03^2 x (1 - 1/N)
    st = bare_state(x, y, np.full(x.size, 0.6), np.full(x.size, 0.8))
    assert local_variance(st).max() < 1e-15


def test_velocity_noise_without_a_mean_flow_does_not_turn_the_axes():
    """Fluid at rest but for velocity noise of 0.03 U a component (the corrector's, as ahead
    of the Rayleigh flow's front). With the local rest speed, 2 sigma ~ 0.085 U, the smoothed
    noise (~0.01 U) stays inside the band and the axes with full neighbourhoods turn only
    with the noise's streamlines (measured rms 0.28-0.35 degrees after 20 updates, three
    seeds). With the global rest speed alone (a tenth of the rms speed, 0.004 U) they follow
    the noise beyond the band (rms 4.4-4.6 degrees). The patch's edge, no scene's, is left
    out."""
    rng = np.random.default_rng(6)
    x, y = patch(rng, n=20)
    inner = np.maximum(np.abs(x), np.abs(y)) < 9.5 - 2 * KERNEL.support
    res = {}
    for noise_rest in (2.0, 0.0):
        strat = AdaptiveOrientation(AdaptiveOrientation.Params(noise_rest=noise_rest))
        st = bare_state(x, y, np.zeros(x.size), np.zeros(x.size), np.zeros(x.size))
        for k in range(20):
            st.p.vx[:] = 0.03 * rng.standard_normal(x.size)
            st.p.vy[:] = 0.03 * rng.standard_normal(x.size)
            st.t = 0.25 * k
            strat.update(st)
        res[noise_rest] = np.degrees(st.p.theta[inner])
    assert inner.sum() > 100
    rms = {k: float(np.sqrt(np.mean(v ** 2))) for k, v in res.items()}
    assert rms[2.0] < 1.0 and rms[0.0] > 2.5, rms


def _boosted_axes(strat, vx, vy, boost, rng_seed=7, updates=5, theta0=0.6):
    """Axes after ``updates`` updates of a sheared, noisy patch whose velocity is boosted by
    ``boost`` along x: the same particles, the same noise; every axis starts at ``theta0``."""
    rng = np.random.default_rng(rng_seed)
    x, y = patch(rng, n=16)
    st = bare_state(x, y, np.zeros(x.size), np.zeros(x.size), np.full(x.size, theta0))
    for k in range(updates):
        st.p.vx[:] = vx(x, y) + 0.02 * rng.standard_normal(x.size) + boost
        st.p.vy[:] = vy(x, y) + 0.02 * rng.standard_normal(x.size)
        st.t = 0.25 * k
        strat.update(st)
    return st.p.theta.copy(), np.maximum(np.abs(x), np.abs(y)) < 7.5 - 2 * KERNEL.support


@pytest.mark.parametrize("follow", ["velocity", "gradient"])
def test_only_the_gradient_axes_are_the_same_in_a_moving_frame(follow):
    """A vortex-like shear u = 0.1 (y, -0.5 x) seen from a frame moving at -2 U along x: the
    velocity axes all turn along the boost, the gradient axes (L is the same in both frames)
    agree with the frame at rest to round-off, having turned from their start."""
    cls = AdaptiveOrientation
    shear_u, shear_v = (lambda x, y: 0.1 * y), (lambda x, y: -0.05 * x)
    got = {}
    for boost in (0.0, 2.0):
        strat = cls(cls.Params(follow=follow, max_turn_deg=None))
        got[boost], inner = _boosted_axes(strat, shear_u, shear_v, boost)
    assert np.median(axis_error(got[0.0][inner], 0.6)) > 0.3  # they did turn (to ~x)
    gap = axis_error(got[2.0][inner], got[0.0][inner])
    if follow == "gradient":
        assert gap.max() < 1e-9, gap.max()
    else:
        assert np.median(gap) > 0.1, np.median(gap)


def test_gradient_axes_lie_along_a_planar_shear_for_either_sign():
    """v = gamma (n . r) t along t at 30 degrees: the slip direction is t whatever the sign of
    gamma and the frame's speed, from axes that start at 0.6 rad."""
    cls = AdaptiveOrientation
    phi = np.radians(30.0)
    tx, ty, nx, ny = np.cos(phi), np.sin(phi), -np.sin(phi), np.cos(phi)
    # noise_rest 0: the local rest speed counts a shear's own spread over the disc as noise,
    # and its blend holds the axes 2.5 degrees (median) towards where they started
    for gamma, boost in ((0.3, 0.0), (-0.3, 0.0), (0.3, 3.0)):
        strat = cls(cls.Params(follow="gradient", max_turn_deg=None, dead_band_deg=0.0,
                               noise_rest=0.0))
        theta, inner = _boosted_axes(strat, lambda x, y: gamma * (nx * x + ny * y) * tx,
                                     lambda x, y: gamma * (nx * x + ny * y) * ty, boost,
                                     updates=1)
        assert np.degrees(axis_error(theta[inner], phi)).max() < 2.0, (gamma, boost)


def test_gradient_axes_pass_the_orientation_checks():
    from sphlab.testing import check_orientation
    check_orientation(AdaptiveOrientation(AdaptiveOrientation.Params(follow="gradient")))
