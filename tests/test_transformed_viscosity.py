"""The transformed viscosity (paper Eq. 8-9) against independent references.

C_ab's extremes as the paper states them (alpha/beta on the minor axis, beta/alpha on the
major axis, 1 for the circle); Eq. 9 written out in the kernel frame; Morris for f = 0; Newton's
third law; and the continuum limit of the operator, the analytic Laplacian nu (u_xx + u_yy):
the sum over neighbours becomes a quadrature whose second moments must be the identity.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest

from sphlab.kernels.elliptic import EllipticKernel
from sphlab.kernels.m4 import m4_dshape
from sphlab.kernels.tensor import grad_w_g, tensor_arrays
from sphlab.loop_inputs import Kern, Props
from sphlab.neighbors import build
from sphlab.registry import registry
from sphlab.specialize import engine_passes
from sphlab.viscosity import ViscousNumbers
from sphlab.viscosity.morris import MorrisViscosity, morris_pair
from sphlab.viscosity.transformed import (TransformedViscosity, transform_coefficient,
                                          transformed_pair)
from sphlab.walls.normal_only import NormalOnlyWall


def kernel(f, rule="sqrt", h=1.0):
    return EllipticKernel(EllipticKernel.Params(f=f, axes_rule=rule, h=h))


def q2(k, theta, r):
    a, b = k.axes()
    g = [float(c[0]) for c in tensor_arrays(np.array([theta]), a, b)]
    u = g[0] * r[0] + g[1] * r[1]
    v = g[2] * r[0] + g[3] * r[1]
    return u * u + v * v


def test_registered():
    assert registry("viscosity").get("transformed") is TransformedViscosity


@pytest.mark.parametrize("f,rule", [(0.3, "sqrt"), (0.6, "sqrt"), (0.9, "sqrt"), (0.5, "linear")])
@pytest.mark.parametrize("theta", [0.0, 0.8, -2.0])
@pytest.mark.parametrize("dist", [0.4, 1.0, 2.5])
def test_coefficient_extremes(f, rule, theta, dist):
    """Both kernels along theta: C = alpha/beta across (minor axis), beta/alpha along (major)."""
    k = kernel(f, rule)
    a, b = k.axes()
    h2 = k.params.h ** 2
    major = dist * np.array([math.cos(theta), math.sin(theta)])
    minor = dist * np.array([-math.sin(theta), math.cos(theta)])
    for r, expect in ((minor, a / b), (major, b / a)):
        qq = q2(k, theta, r)
        assert transform_coefficient(*r, qq, qq, h2) == pytest.approx(expect, rel=1e-12)


@pytest.mark.parametrize("f", [0.4, 0.7])
def test_coefficient_is_eq9_in_each_frame_and_their_mean(f):
    """C = ((beta r_x')^2 + (alpha r_y')^2) / (h^2 |r|^2) with r' in a's (b's) kernel frame."""
    k = kernel(f, h=1.2)
    a, b = k.axes()
    h = k.params.h
    rng = np.random.default_rng(0)
    for _ in range(20):
        r = rng.normal(size=2)
        ta, tb = rng.uniform(-np.pi, np.pi, 2)

        def eq9(t):
            xp = r[0] * math.cos(t) + r[1] * math.sin(t)
            yp = -r[0] * math.sin(t) + r[1] * math.cos(t)
            return ((b * xp) ** 2 + (a * yp) ** 2) / (h * h * (r @ r))

        c = transform_coefficient(*r, q2(k, ta, r), q2(k, tb, r), h * h)
        assert c == pytest.approx(0.5 * (eq9(ta) + eq9(tb)), rel=1e-12)
        assert b / a - 1e-12 <= c <= a / b + 1e-12


def test_coincident_particles_are_finite():
    assert transform_coefficient(0.0, 0.0, 0.0, 0.0, 1.0) == 1.0
    assert transformed_pair(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0,
                            ViscousNumbers(0.1, 0.01, 1.0)) == (0.0, 0.0)


def test_equal_to_morris_for_f0():
    """Pair by pair, and for a whole random particle set through the compiled pass."""
    k = kernel(0.0, h=1.3)
    rng = np.random.default_rng(1)
    for _ in range(50):
        r = rng.uniform(-2.5, 2.5, 2)
        args = (*r, *rng.normal(size=4), *rng.uniform(0.9, 1.1, 3))
        prm = ViscousNumbers(0.15, 0.0169, 1.69)
        qq = q2(k, rng.uniform(-3, 3), r)
        got = transformed_pair(*args, qq, q2(k, rng.uniform(-3, 3), r), prm)
        ref = morris_pair(*args, qq, qq, prm)
        assert got == pytest.approx(ref, rel=1e-14, abs=1e-300)
    s = _particles(rng)
    ref = _viscous(k, MorrisViscosity(MorrisViscosity.Params(nu=0.15)), s, iso=False)
    got = _viscous(k, TransformedViscosity(TransformedViscosity.Params(nu=0.15)), s, iso=False)
    assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max()


def _particles(rng, n=12):
    g = np.arange(n) + 0.5
    X, Y = np.meshgrid(g, g, indexing="ij")
    N = n * n
    return {"x": (X.ravel() + rng.uniform(-0.25, 0.25, N)) % n,
            "y": (Y.ravel() + rng.uniform(-0.25, 0.25, N)) % n,
            "vx": rng.normal(0, 0.3, N), "vy": rng.normal(0, 0.3, N),
            "m": rng.uniform(0.8, 1.2, N), "theta": rng.uniform(-np.pi, np.pi, N),
            "period": np.array([float(n), float(n)])}


def _viscous(k, visc, s, iso=None):
    P = engine_passes(k, NormalOnlyWall(), visc)  # no walls here: the model is not used
    a, b = k.axes()
    n = s["x"].size
    g = tensor_arrays(s["theta"], a, b)
    sdet = np.full(n, k.sigma / (a * b))
    nl = build(s["x"], s["y"], np.zeros(2), s["period"], k.radius)
    iso = (not k.anisotropic) if iso is None else iso
    rho = np.zeros(n)
    kern = Kern.of(iso, sdet, *g)
    P.density_pass(k.shape(0.0), kern, nl.rows, s["x"], s["y"], s["period"], s["m"], n, rho)
    acc = np.zeros((2, n))
    zeros = np.zeros(n, np.int8)
    props = Props(s["m"], np.zeros(n), np.zeros(n), zeros, zeros, np.zeros(n))
    P.viscosity_pass(kern, nl.rows, s["x"], s["y"], s["period"], props, s["vx"], s["vy"], rho, n,
                     False, visc.compiled_params({"kernel": k}), acc[0], acc[1])
    return acc


@pytest.mark.parametrize("f", [0.3, 0.6, 0.8])
def test_conserves_linear_momentum(f):
    """Random orientations, masses and velocities in a periodic box: sum_a m_a a_a = 0."""
    s = _particles(np.random.default_rng(2))
    acc = _viscous(kernel(f), TransformedViscosity(TransformedViscosity.Params(nu=0.15)), s)
    assert np.abs(acc @ s["m"]).max() < 1e-13 * np.abs(acc).sum(axis=1).max()


@nb.njit
def _second_moments(pair, dshape, sigma_det, g00, g01, g10, g11, h2, half, d):
    """D_ij with sum_b (operator pair) (v_a - v_b) -> D_ij d_i d_j v, for a continuum of
    neighbours of volume d^2 (rho = 1, nu = 1, eta = 0): D = -sum_b k_b r_i r_j / 2."""
    n = int(2.0 * half / d) + 1
    dxx = dyy = dxy = 0.0
    for i in range(n):
        rx = -half + (i + 0.5) * d
        for j in range(n):
            ry = -half + (j + 0.5) * d
            gx, gy = grad_w_g(dshape, sigma_det, rx, ry, g00, g01, g10, g11)
            u = g00 * rx + g01 * ry
            v = g10 * rx + g11 * ry
            qq = u * u + v * v
            kx, _ = pair(rx, ry, 1.0, 0.0, gx, gy, 1.0, 1.0, d * d, qq, qq,
                         ViscousNumbers(1.0, 0.0, h2))
            dxx -= 0.5 * kx * rx * rx
            dyy -= 0.5 * kx * ry * ry
            dxy -= 0.5 * kx * rx * ry
    return dxx, dyy, dxy


@pytest.mark.parametrize("f,rule", [(0.3, "sqrt"), (0.6, "sqrt"), (0.8, "sqrt"), (0.6, "linear")])
@pytest.mark.parametrize("theta", [0.0, 0.5])
def test_continuum_limit_is_the_isotropic_laplacian(f, rule, theta):
    """With C_ab the operator tends to nu (u_xx + u_yy) for every f and orientation: D = I.
    Without it (Morris), the elliptic kernel diffuses 2 alpha/(alpha + beta) along the major
    axis and 2 beta/(alpha + beta) across it: the anisotropy Eq. 9 removes."""
    k = kernel(f, rule)
    a, b = k.axes()
    g = [float(c[0]) for c in tensor_arrays(np.array([theta]), a, b)]
    sd = k.sigma / (a * b)
    d = b / 60
    dxx, dyy, dxy = _second_moments(transformed_pair, m4_dshape, sd, *g, 1.0, 2.02 * a, d)
    assert (dxx, dyy, dxy) == pytest.approx((1.0, 1.0, 0.0), abs=2e-3)
    mxx, myy, mxy = _second_moments(morris_pair, m4_dshape, sd, *g, 1.0, 2.02 * a, d)
    c, s = math.cos(theta), math.sin(theta)
    dm, dn = 2 * a / (a + b), 2 * b / (a + b)  # along the major and the minor axis
    expect = (dm * c * c + dn * s * s, dm * s * s + dn * c * c, (dm - dn) * c * s)
    assert (mxx, myy, mxy) == pytest.approx(expect, abs=2e-3)
    assert abs(mxx - myy) > 0.1 * f  # so the first check was not vacuous
