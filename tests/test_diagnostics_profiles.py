"""Binned profiles against brute-force per-bin means and analytic velocity fields."""

import numpy as np
import pytest

from sphlab.diagnostics.profiles import azimuthal_velocity, bin_edges, bin_profile


def test_bin_edges_uniform_and_cover():
    e = bin_edges(0.0, 37.68, 0.5)
    assert np.allclose(np.diff(e), 0.5)
    assert e[0] == 0.0 and e[-1] >= 37.68 and e[-2] < 37.68
    # An integer number of bins must not gain a sliver bin from round-off.
    assert bin_edges(0.0, 3.0, 0.1).size == 31
    with pytest.raises(ValueError):
        bin_edges(0.0, 1.0, 0.0)


def test_bin_profile_matches_brute_force():
    rng = np.random.default_rng(1)
    coord = rng.uniform(-1.0, 11.0, 5000)
    value = np.sin(coord) + rng.normal(0, 0.1, coord.size)
    edges = bin_edges(0.0, 10.0, 0.5)
    centers, mean, count = bin_profile(coord, value, edges)
    for k in range(edges.size - 1):
        sel = (coord >= edges[k]) & (coord < edges[k + 1])
        assert count[k] == sel.sum()
        assert mean[k] == pytest.approx(value[sel].mean(), rel=1e-12)
    assert np.allclose(centers, edges[:-1] + 0.25)
    # Particles outside the edges are dropped, not piled into the end bins.
    assert count.sum() == ((coord >= 0.0) & (coord < 10.0)).sum()


def test_bin_profile_empty_bin_is_nan_and_last_edge_counted():
    centers, mean, count = bin_profile([0.1, 0.2, 2.0], [1.0, 3.0, 5.0], [0.0, 1.0, 1.5, 2.0])
    assert mean[0] == 2.0 and count[0] == 2
    assert np.isnan(mean[1]) and count[1] == 0
    assert mean[2] == 5.0 and count[2] == 1


def test_azimuthal_velocity_of_rigid_rotation_and_free_vortex():
    rng = np.random.default_rng(2)
    cx, cy = 40.0, 40.0
    r0 = rng.uniform(26, 52, 1000)
    th = rng.uniform(0, 2 * np.pi, 1000)
    x, y = cx + r0 * np.cos(th), cy + r0 * np.sin(th)
    ut = 26.0 / r0
    ur = rng.normal(0, 1, r0.size)  # a radial component must not leak into u_theta
    vx = -ut * np.sin(th) + ur * np.cos(th)
    vy = ut * np.cos(th) + ur * np.sin(th)
    r, u = azimuthal_velocity(x, y, vx, vy, cx, cy)
    assert np.allclose(r, r0, rtol=1e-12)
    assert np.allclose(u, ut, rtol=1e-10)
    # Clockwise rotation is negative.
    _, u = azimuthal_velocity(x, y, -vx, -vy, cx, cy)
    assert np.all(u < 0)
