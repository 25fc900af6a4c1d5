"""The elliptic M4 kernel (paper Eq. 6-7) and the symmetrised pair passes it runs through.

References are independent of the code under test: the ellipse geometry of Eq. 7 written out
here, grid quadrature, central finite differences, rigid rotations of the whole particle set,
Newton's third law (linear momentum), and the circular M4 kernel for f = 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from quadrature import grid_integral
from sphlab.kernels.elliptic import EllipticKernel
from sphlab.kernels.m4 import M4Kernel
from sphlab.kernels.tensor import grad_w_g, tensor_arrays, w_g
from sphlab.loop_inputs import Kern, Props
from sphlab.neighbors import build
from sphlab.particles import WALL
from sphlab.registry import registry
from sphlab.specialize import engine_passes
from sphlab.viscosity.transformed import TransformedViscosity
from sphlab.walls.normal_only import NormalOnlyWall

SIGMA = 10.0 / (7.0 * math.pi)


def elliptic(f, h=1.0, rule="sqrt"):
    return EllipticKernel(EllipticKernel.Params(f=f, h=h, axes_rule=rule))


def tensor(kernel, theta):
    a, b = kernel.axes()
    return [float(c[0]) for c in tensor_arrays(np.array([theta]), a, b)]


# ---------------------------------------------------------------------------------------------
# The plugin


def test_registered_and_validated():
    assert registry("kernel").get("elliptic") is EllipticKernel
    for bad in ({"f": -0.1}, {"f": 1.0}, {"f": 1.5}, {"axes_rule": "square"}, {"h": 0.0}):
        with pytest.raises(ValidationError):
            EllipticKernel.Params(**bad)
    assert EllipticKernel.shape is M4Kernel.shape and EllipticKernel.dshape is M4Kernel.dshape


@pytest.mark.parametrize("f", [0.0, 0.2, 0.5, 0.6, 0.9])
@pytest.mark.parametrize("h", [1.0, 1.3])
def test_axes_follow_eq7(f, h):
    """sqrt rule: alpha = h/sqrt(1-f), beta = h sqrt(1-f); linear: h/(1-f), h(1-f)."""
    a, b = elliptic(f, h).axes()
    assert a == pytest.approx(h / math.sqrt(1 - f), rel=1e-15)
    assert b == pytest.approx(h * math.sqrt(1 - f), rel=1e-15)
    assert b / a == pytest.approx(1 - f, rel=1e-14)
    a, b = elliptic(f, h, "linear").axes()
    assert (a, b) == pytest.approx((h / (1 - f), h * (1 - f)), rel=1e-15)
    assert a * b == pytest.approx(h * h, rel=1e-14)  # both rules keep the contour areas
    k = elliptic(f, h)
    assert k.radius == pytest.approx(2 * h / math.sqrt(1 - f))
    assert k.anisotropic == (f > 0)


def test_f0_is_the_circular_m4():
    for h in (1.0, 1.4):
        k, m4 = elliptic(0.0, h), M4Kernel(M4Kernel.Params(h=h))
        assert k.axes() == m4.axes() and not k.anisotropic
        assert (k.sigma, k.support, k.radius) == (m4.sigma, m4.support, m4.radius)


# ---------------------------------------------------------------------------------------------
# W and grad W


CASES = [("sqrt", f) for f in np.round(np.arange(0.0, 0.91, 0.1), 2)] + [
    ("linear", f) for f in (0.3, 0.6, 0.8)]


@pytest.mark.parametrize("rule,f", CASES)
@pytest.mark.parametrize("theta", [0.0, 0.6, math.pi / 2, -2.3])
def test_integrates_to_one(rule, f, theta):
    """Midpoint quadrature in world coordinates over a box holding the rotated support."""
    k = elliptic(float(f), 1.0, rule)
    a, b = k.axes()
    total = grid_integral(k.shape, k.sigma / (a * b), *tensor(k, theta), 2.02 * a, b / 40)
    assert total == pytest.approx(1.0, abs=2e-4)


def _fd_grad(k, g, r, eps=1e-6):
    a, b = k.axes()
    sd = k.sigma / (a * b)
    w = lambda x, y: w_g(k.shape, sd, x, y, *g)  # noqa: E731
    return np.array([(w(r[0] + eps, r[1]) - w(r[0] - eps, r[1])) / (2 * eps),
                     (w(r[0], r[1] + eps) - w(r[0], r[1] - eps)) / (2 * eps)])


@pytest.mark.parametrize("f,theta", [(0.3, 0.4), (0.6, -1.1), (0.6, 2.0), (0.8, 0.9)])
@pytest.mark.parametrize("r", [(0.3, 0.2), (-0.9, 0.4), (1.2, -0.5), (0.05, -0.6), (1.9, 0.3),
                               (-0.4, -0.45)])
def test_gradient_against_finite_differences(f, theta, r):
    k = elliptic(f)
    a, b = k.axes()
    g = tensor(k, theta)
    grad = np.array(grad_w_g(k.dshape, k.sigma / (a * b), *r, *g))
    assert np.allclose(grad, _fd_grad(k, g, r), rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("f,theta", [(0.5, 0.4), (0.6, -2.0), (0.8, 1.2)])
@pytest.mark.parametrize("q,phi", [(0.5, 0.3), (1.2, 1.0), (1.7, 2.4), (0.9, -0.8)])
def test_gradient_is_normal_to_the_contours(f, theta, q, phi):
    """On the contour (alpha q cos phi, beta q sin phi) in the kernel frame, grad W is
    perpendicular to the tangent (-alpha sin phi, beta cos phi), and not radial."""
    k = elliptic(f)
    a, b = k.axes()
    c, s = math.cos(theta), math.sin(theta)
    rot = np.array([[c, -s], [s, c]])
    r = rot @ np.array([a * q * math.cos(phi), b * q * math.sin(phi)])
    tangent = rot @ np.array([-a * math.sin(phi), b * math.cos(phi)])
    grad = np.array(grad_w_g(k.dshape, k.sigma / (a * b), *r, *tensor(k, theta)))
    gn = np.linalg.norm(grad)
    assert abs(grad @ tangent) / (gn * np.linalg.norm(tangent)) < 1e-12
    assert abs(r[0] * grad[1] - r[1] * grad[0]) / (gn * np.linalg.norm(r)) > 0.05
    assert r @ grad < 0


def test_support_ends_on_the_ellipse():
    k = elliptic(0.6)
    a, b = k.axes()
    theta = 0.7
    g = tensor(k, theta)
    e = np.array([math.cos(theta), math.sin(theta)])
    n = np.array([-math.sin(theta), math.cos(theta)])
    sd = k.sigma / (a * b)
    for axis, scale in [(e, a), (n, b)]:
        assert w_g(k.shape, sd, *(0.999 * 2 * scale * axis), *g) > 0.0
        assert w_g(k.shape, sd, *(1.001 * 2 * scale * axis), *g) == 0.0


# ---------------------------------------------------------------------------------------------
# The compiled passes with per-particle orientations


def particle_set(rng, n=10, walls=True):
    """A jittered n x n patch of fluid, optionally over two rows of no-slip wall particles."""
    g = np.arange(n) + 0.5
    X, Y = np.meshgrid(g, g, indexing="ij")
    fx = X.ravel() + rng.uniform(-0.25, 0.25, n * n)
    fy = Y.ravel() + rng.uniform(-0.25, 0.25, n * n) + 2.0
    wx, wy = (np.meshgrid(g, np.array([0.5, 1.5]), indexing="ij") if walls else (g[:0], g[:0]))
    nf, nw = fx.size, np.size(wx)
    s = {
        "x": np.concatenate([fx, np.ravel(wx)]), "y": np.concatenate([fy, np.ravel(wy)]),
        "vx": rng.normal(0, 0.3, nf + nw), "vy": rng.normal(0, 0.3, nf + nw),
        "m": rng.uniform(0.8, 1.2, nf + nw), "theta": rng.uniform(-np.pi, np.pi, nf + nw),
        "kind": np.r_[np.zeros(nf, np.int8), np.full(nw, WALL, np.int8)],
        "nx": np.zeros(nf + nw), "ny": np.r_[np.zeros(nf), np.ones(nw)],
        "noslip": np.r_[np.zeros(nf, np.int8), np.ones(nw, np.int8)],
    }
    return s, nf


def evaluate(kernel, s, nf, period=(0.0, 0.0), visc=None, iso=None, rho0=1.0):
    """(rho, corrector dv, viscous acceleration) from the engine's compiled passes."""
    visc = visc or TransformedViscosity(TransformedViscosity.Params(nu=0.1))
    P = engine_passes(kernel, NormalOnlyWall(), visc)
    a, b = kernel.axes()
    x, y, n = s["x"], s["y"], s["x"].size
    g = tensor_arrays(s["theta"], a, b)
    sdet = np.full(n, kernel.sigma / (a * b))
    period = np.asarray(period, float)
    nl = build(x, y, np.zeros(2), period, kernel.radius, n_first=nf)  # fluid first in each row
    iso = (not kernel.anisotropic) if iso is None else iso
    rho, pt = np.zeros(n), np.zeros(n)
    kern = Kern.of(iso, sdet, *g)
    props = Props(s["m"], s["nx"], s["ny"], s["kind"], s["noslip"], np.zeros(n))  # flat walls
    P.density_pass(kernel.shape(0.0), kern, nl.rows, x, y, period, s["m"], n, rho)
    P.homogenisation_pressure(rho, rho0, pt, n)
    dv = np.zeros((2, nf))
    P.pressure_pass(kern, nl.rows, x, y, period, props, pt, nf, 1.6, False, (), dv[0], dv[1])
    acc = np.zeros((2, nf))
    vprm = visc.compiled_params({"kernel": kernel})
    P.viscosity_pass(kern, nl.rows, x, y, period, props, s["vx"], s["vy"], rho, nf, False, vprm,
                     acc[0], acc[1])
    return rho, dv, acc


def rotated(s, phi, centre=(5.0, 5.0)):
    c, sn = math.cos(phi), math.sin(phi)
    out = dict(s)
    x, y = s["x"] - centre[0], s["y"] - centre[1]
    out["x"], out["y"] = c * x - sn * y, sn * x + c * y
    for u, v in (("vx", "vy"), ("nx", "ny")):
        out[u], out[v] = c * s[u] - sn * s[v], sn * s[u] + c * s[v]
    out["theta"] = s["theta"] + phi
    return out


@pytest.mark.parametrize("f,phi", [(0.6, 0.7), (0.3, -2.0), (0.8, math.pi / 3)])
def test_rotating_particles_and_orientations_rotates_every_result(f, phi):
    k = elliptic(f)
    s, nf = particle_set(np.random.default_rng(1))
    rho, dv, acc = evaluate(k, s, nf)
    rho2, dv2, acc2 = evaluate(k, rotated(s, phi), nf)
    R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    assert np.allclose(rho2, rho, rtol=1e-12, atol=0)
    for u, u2 in ((dv, dv2), (acc, acc2)):
        scale = np.abs(u).max()
        assert scale > 1e-3  # the quantities are not trivially zero
        assert np.abs(u2 - R @ u).max() < 1e-11 * scale
    # and not by accident: turning the orientations alone changes the results
    s3 = dict(s, theta=s["theta"] + 0.5)
    rho3, dv3, _ = evaluate(k, s3, nf)
    assert np.abs(rho3 - rho).max() > 1e-3


@pytest.mark.parametrize("f", [0.3, 0.6, 0.8])
def test_symmetrised_corrector_conserves_linear_momentum(f):
    """No walls, periodic box, random masses and orientations: sum_a m_a dv_a = 0."""
    k = elliptic(f)
    s, nf = particle_set(np.random.default_rng(2), n=12, walls=False)
    s["y"] -= 2.0
    period = (12.0, 12.0)
    rho, dv, acc = evaluate(k, s, nf, period, rho0=1.02)
    m = s["m"][:nf]
    for u in (dv, acc):
        assert np.abs(u @ m).max() < 1e-13 * np.abs(u).sum(axis=1).max()
    # The test has teeth: one particle's kernel alone (iso=True skips b's half) does not conserve.
    _, dv1, _ = evaluate(k, s, nf, period, iso=True, rho0=1.02)
    assert np.abs(dv1 @ m).max() > 1e-3 * np.abs(dv1).sum(axis=1).max()


def test_f0_reproduces_m4_through_the_anisotropic_path():
    """f = 0 with random orientations, evaluated as if anisotropic (both halves, tensors
    rotated), equals the circular M4 path to round-off."""
    s, nf = particle_set(np.random.default_rng(3))
    m4 = M4Kernel()
    visc_m = registry("viscosity").get("morris")
    ref = evaluate(m4, s, nf, visc=visc_m(visc_m.Params(nu=0.1)), rho0=1.01)
    got = evaluate(elliptic(0.0), s, nf, iso=False, rho0=1.01)
    for r, g in zip(ref, got):
        assert np.abs(g - r).max() <= 1e-13 * np.abs(r).max()


def test_f0_run_is_the_m4_run():
    """A whole (short) Rayleigh run: kernel elliptic with f = 0 gives the m4 run's particles to
    round-off (transformed's C_ab = h^2 |G r|^2 / |r|^2 is 1 only up to the last bit under
    the pair loops' fused multiply-adds)."""
    from sphlab.config import load_config
    from sphlab.run import simulate

    base = ["scene.length=6", "scene.height=10", "run.t_end=5", "run.snapshots=1",
            "run.figures=false", "scheme.relax_steps=10"]
    a = simulate(load_config("configs/rayleigh.yaml", base))
    b = simulate(load_config("configs/rayleigh.yaml", base + [
        "kernel.name=elliptic", "kernel.f=0", "viscosity.name=transformed"]))
    pa, pb = a.snapshots[-1][1], b.snapshots[-1][1]
    for key in ("x", "y", "vx", "vy"):
        np.testing.assert_allclose(pb[key], pa[key], rtol=0, atol=1e-10)


def test_flattened_kernel_lowers_the_rayleigh_effective_viscosity():
    """The paper's claim (Sec. 3.3): with major axes along the flow (fixed along x), f = 0.6
    gives a lower nu_eff / nu than the circular kernel. A short, narrow run (the paper's is
    t = 250 over a wider strip) at h = 1.3 spacings, where the flattened kernel's minor axis
    still reaches the next layer (at h = spacing its profile is no diffusion profile: the erfc
    fit is flagged 'not diffusive'). Read by the momentum-flux estimator, which needs no wall
    position: 1.31 (circular) against 1.11 when measured."""
    from sphlab.config import load_config
    from sphlab.run import simulate

    base = ["scene.length=10", "run.t_end=50", "run.snapshots=0", "run.figures=false",
            "kernel.name=elliptic", "kernel.h=1.3", "viscosity.name=transformed",
            "orientation.name=fixed", "orientation.angle_deg=0"]
    got = {}
    for f in (0.0, 0.6):
        m = simulate(load_config("configs/rayleigh.yaml", base + [f"kernel.f={f}"])).metrics
        assert m["status"] == "ok", m["status_reason"]
        got[f] = m["nu_flux_ratio"]
    assert got[0.6] < got[0.0] - 0.1, got


def test_minor_reach_is_reported_and_warned_below_the_measured_bound():
    """What bounded f = 0.8 at h = 1.3 (every scene and seed unstable; docs/results.md): the
    support reaches 1.16 spacings across the minor axis. The run says so, and not for the
    stable f = 0.6, h = 1.3 (1.64) nor for any circular kernel."""
    from types import SimpleNamespace

    from sphlab.kernels.m4 import M4Kernel

    scene = SimpleNamespace(lattice_spacing=lambda: (1.0, 1.0))
    flat = EllipticKernel(EllipticKernel.Params(f=0.8, h=1.3)).describe(scene)
    assert flat["kernel_minor_reach"] == pytest.approx(2 * 1.3 * math.sqrt(0.2))
    assert "minor axis" in flat["warnings"][0]
    ok = EllipticKernel(EllipticKernel.Params(f=0.6, h=1.3)).describe(scene)
    assert ok["kernel_minor_reach"] == pytest.approx(1.644, abs=1e-3) and "warnings" not in ok
    assert "warnings" not in M4Kernel(M4Kernel.Params(h=0.7)).describe(scene)
