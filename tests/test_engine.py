"""The engine's passes named after the physics (st.engine) against numpy sums over every pair of a
jittered periodic box (M4, h = dx = 1, straight from the formula), and the pressure force's
linear momentum (antisymmetric pair terms: sum_a m_a a_a = 0)."""

from __future__ import annotations

import numpy as np
import pytest

from transport_cases import box, m4_grad_brute

L = 16.0


def m4_brute(rx, ry):
    """W_ab for all pairs (M4, h = 1)."""
    q = np.hypot(rx, ry)
    w = np.where(q < 1, 1 - 1.5 * q * q + 0.75 * q ** 3,
                 np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    return 10 / (7 * np.pi) * w


@pytest.fixture(scope="module")
def state():
    scheme, st = box("wcsph")
    st.neighbors_at(st.p.x, st.p.y)
    return st


def test_summation_density_is_the_sum_of_m_w_over_every_pair(state):
    st, p = state, state.p
    st.engine.summation_density(p.x, p.y)
    rx, ry, _, _ = m4_grad_brute(p.x, p.y, L)
    ref = m4_brute(rx, ry) @ p.m
    assert np.max(np.abs(p.rho - ref)) < 1e-12 * ref.max()


def test_pressure_force_matches_the_pair_sum_and_keeps_linear_momentum(state):
    st, p, nf = state, state.p, state.nf
    st.engine.summation_density(p.x, p.y)
    pt = np.random.default_rng(5).standard_normal(len(p))
    ax, ay = np.zeros(nf), np.zeros(nf)
    st.engine.pressure_force(p.x, p.y, pt, 1.7, ax, ay)
    _, _, gx, gy = m4_grad_brute(p.x, p.y, L)
    f = p.m[None, :] * (pt[:, None] + pt[None, :])
    refx, refy = -1.7 * np.sum(f * gx, axis=1), -1.7 * np.sum(f * gy, axis=1)
    scale = np.max(np.hypot(refx, refy))
    assert np.max(np.hypot(ax - refx, ay - refy)) < 1e-12 * scale
    assert abs(np.dot(p.m, ax)) < 1e-12 * scale * p.m.sum()
    assert abs(np.dot(p.m, ay)) < 1e-12 * scale * p.m.sum()


@pytest.mark.parametrize("dhc", [0.0, 0.7])
def test_continuity_rate_is_the_divergence_sum_plus_delta_sph_diffusion(state, dhc):
    st, p, nf = state, state.p, state.nf
    st.engine.summation_density(p.x, p.y)
    out = np.zeros(nf)
    st.engine.continuity_rate(p.x, p.y, dhc, 0.01, out)
    rx, ry, gx, gy = m4_grad_brute(p.x, p.y, L)
    dvx, dvy = p.vx[:, None] - p.vx[None, :], p.vy[:, None] - p.vy[None, :]
    rho = p.rho
    div = np.sum(p.m[None, :] * (dvx * gx + dvy * gy), axis=1)
    diff = np.sum((p.m / rho)[None, :] * 2 * (rho[:, None] - rho[None, :]) * (rx * gx + ry * gy)
                  / (rx * rx + ry * ry + 0.01), axis=1)
    ref = div + dhc * diff
    assert np.max(np.abs(out - ref)) < 1e-12 * np.max(np.abs(ref))
    assert dhc == 0.0 or np.max(np.abs(diff)) > 1e-3 * np.max(np.abs(div))  # it is seen
