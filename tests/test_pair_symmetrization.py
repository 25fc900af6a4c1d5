"""The two pair symmetrisations: even kernels, antisymmetric gradients, momentum conservation."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab.kernels.m4 import M4Kernel, m4_dshape, m4_shape
from sphlab.kernels.symmetrization import PAIRS
from sphlab.kernels.tensor import tensor_arrays, w_g
from sphlab.registry import registry

SIGMA = M4Kernel.sigma


def _two_tensors(rng, f=0.6, h=1.0):
    a, b = h / np.sqrt(1 - f), h * np.sqrt(1 - f)
    theta = rng.uniform(0, np.pi, 2)
    g = tensor_arrays(theta, a, b)
    ga = tuple(float(c[0]) for c in g)
    gb = tuple(float(c[1]) for c in g)
    s = SIGMA / (a * b)
    return s, ga, gb


@pytest.mark.parametrize("pair", sorted(PAIRS))
def test_pair_kernel_is_even_and_its_gradient_odd(pair):
    w, grad = PAIRS[pair]
    rng = np.random.default_rng(1)
    for _ in range(20):
        s, ga, gb = _two_tensors(rng)
        rx, ry = rng.uniform(-2, 2, 2)
        assert w(m4_shape, False, rx, ry, s, s, *ga, *gb) == pytest.approx(
            w(m4_shape, False, -rx, -ry, s, s, *ga, *gb), rel=1e-14, abs=1e-16)
        # swapping a and b is the same pair: both symmetrisations are symmetric in (a, b)
        assert w(m4_shape, False, rx, ry, s, s, *ga, *gb) == pytest.approx(
            w(m4_shape, False, rx, ry, s, s, *gb, *ga), rel=1e-14, abs=1e-16)
        gx, gy = grad(m4_dshape, False, rx, ry, s, s, *ga, *gb)
        hx, hy = grad(m4_dshape, False, -rx, -ry, s, s, *gb, *ga)
        assert (gx, gy) == pytest.approx((-hx, -hy), rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("pair", sorted(PAIRS))
def test_pair_gradient_matches_finite_differences(pair):
    w, grad = PAIRS[pair]
    rng = np.random.default_rng(2)
    eps = 1e-6
    for _ in range(20):
        s, ga, gb = _two_tensors(rng)
        rx, ry = rng.uniform(-1.5, 1.5, 2)
        gx, gy = grad(m4_dshape, False, rx, ry, s, s, *ga, *gb)
        fx = (w(m4_shape, False, rx + eps, ry, s, s, *ga, *gb)
              - w(m4_shape, False, rx - eps, ry, s, s, *ga, *gb)) / (2 * eps)
        fy = (w(m4_shape, False, rx, ry + eps, s, s, *ga, *gb)
              - w(m4_shape, False, rx, ry - eps, s, s, *ga, *gb)) / (2 * eps)
        assert (gx, gy) == pytest.approx((fx, fy), abs=1e-7)


def test_mean_metric_is_blind_to_the_axis_sign_and_integrates_to_one():
    rng = np.random.default_rng(3)
    w, _ = PAIRS["mean_metric"]
    s, ga, gb = _two_tensors(rng)
    neg = tuple(-c for c in ga)  # theta + pi: the same ellipse
    for rx, ry in rng.uniform(-2, 2, (10, 2)):
        assert w(m4_shape, False, rx, ry, s, s, *ga, *neg) == pytest.approx(
            w_g(m4_shape, s, rx, ry, *ga), rel=1e-13, abs=1e-16)
    # the normalisation of the mean-metric kernel, by a fine midpoint rule over its support
    n, L = 801, 3.5
    c = (np.arange(n) + 0.5) / n * 2 * L - L
    total = sum(w(m4_shape, False, float(x), float(y), s, s, *ga, *gb) for x in c[::4] for y in c)
    assert total * (2 * L / n) ** 2 * 4 == pytest.approx(1.0, abs=2e-3)


@pytest.mark.parametrize("pair", sorted(PAIRS))
def test_corrector_with_random_orientations_conserves_linear_momentum(pair):
    from tests.test_scheme_physics import PeriodicBox
    from sphlab.state import State

    kcls = registry("kernel").get("elliptic")
    kernel = kcls(kcls.Params(f=0.6, pair=pair))
    scene = PeriodicBox()
    p, nf, domain = scene.build(kernel, np.random.default_rng(5))
    p.theta[:] = np.random.default_rng(6).uniform(0, 2 * np.pi, p.theta.size)
    regs = {fam: registry(fam) for fam in ("wall_model", "viscosity", "orientation", "scheme")}
    scheme_cls = regs["scheme"].get("density_homogenization")
    scheme = scheme_cls(scheme_cls.Params(dt=0.1, correction=2.0))
    st = State.from_plugins(dict(scene=scene, kernel=kernel, viscosity=regs["viscosity"].get("none")(),
                                 wall_model=regs["wall_model"].get("normal_only")(),
                                 orientation=regs["orientation"].get("fixed")(), scheme=scheme),
                            (p, nf, domain))
    scheme.prepare(st)
    scheme.density(st, p.x, p.y)
    dvx, dvy = np.zeros(nf), np.zeros(nf)
    scheme.correct(st, p.x, p.y, 2.0, dvx, dvy)
    scale = np.sum(p.m[:nf] * np.hypot(dvx, dvy))
    assert scale > 1e-3
    assert abs(np.sum(p.m[:nf] * dvx)) < 1e-12 * scale
    assert abs(np.sum(p.m[:nf] * dvy)) < 1e-12 * scale
