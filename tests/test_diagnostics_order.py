"""|psi_6| on lattices of known order and against an independent all-pairs numpy evaluation."""

import numpy as np
import pytest

from sphlab.diagnostics.order import mean_psi6, psi6
from sphlab.neighbors import build

CUT = 1.2  # between 1 and sqrt(2) spacings: six bonds on the hexagonal lattice, four on the square


def hexagonal(nx, ny, a=1.0):
    """Triangular lattice filling a periodic box exactly (ny even keeps the row shift periodic)."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    x = (i + 0.5 * (j % 2)) * a
    y = j * a * np.sqrt(3) / 2
    return x.ravel(), y.ravel(), np.array([nx * a, ny * a * np.sqrt(3) / 2])


def square(nx, ny, a=1.0):
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return (i * a).ravel(), (j * a).ravel(), np.array([nx * a, ny * a])


def run(x, y, period, cutoff=CUT, n_fluid=None):
    nl = build(x, y, np.zeros(2), period, cutoff)
    n = x.size if n_fluid is None else n_fluid
    return psi6(x, y, period, nl.table, nl.counts, n, cutoff)


def brute_psi6(x, y, period, cutoff):
    dx = x[None, :] - x[:, None]
    dy = y[None, :] - y[:, None]
    dx -= period[0] * np.rint(dx / period[0])
    dy -= period[1] * np.rint(dy / period[1])
    d = np.hypot(dx, dy)
    bond = (d < cutoff) & (d > 0)
    z = np.where(bond, np.exp(6j * np.arctan2(dy, dx)), 0)
    return np.abs(z.sum(1)) / bond.sum(1)


def test_hexagonal_lattice_is_one_everywhere_including_the_edges():
    x, y, period = hexagonal(12, 10)
    p = run(x, y, period)
    assert np.allclose(p, 1.0, atol=1e-12)
    # A rigid shift, wrapped back into the box, changes nothing.
    p = run((x + 0.37) % period[0], (y + 0.81) % period[1], period)
    assert np.allclose(p, 1.0, atol=1e-12)


def test_square_lattice_is_zero():
    # Edge particles keep all four bonds only through the minimum image: without it they would
    # have three (|1 - 1 + 1| / 3 = 1/3) or two.
    x, y, period = square(10, 10)
    p = run(x, y, period)
    assert np.allclose(p, 0.0, atol=1e-12)


def test_random_positions_small_and_match_brute_force():
    rng = np.random.default_rng(7)
    period = np.array([20.0, 20.0])
    x, y = rng.uniform(0, 20, 400), rng.uniform(0, 20, 400)
    p = run(x, y, period, cutoff=1.5)
    ref = brute_psi6(x, y, period, 1.5)
    assert np.allclose(p, ref, equal_nan=True, rtol=1e-12)
    m = mean_psi6(x, y, period, *_nl(x, y, period, 1.5), 400, 1.5)
    # ~7 bonds of random direction: E|psi_6| ~ sqrt(pi) / 2 / sqrt(7) ~ 0.33.
    assert 0.2 < m < 0.5


def _nl(x, y, period, cutoff):
    nl = build(x, y, np.zeros(2), period, cutoff)
    return nl.table, nl.counts


def test_perturbed_lattice_in_between_and_matches_brute_force():
    rng = np.random.default_rng(8)
    x, y, period = hexagonal(12, 10)
    x = (x + rng.normal(0, 0.08, x.size)) % period[0]
    y = (y + rng.normal(0, 0.08, y.size)) % period[1]
    p = run(x, y, period, cutoff=1.3)
    assert np.allclose(p, brute_psi6(x, y, period, 1.3), rtol=1e-12)
    assert 0.6 < p.mean() < 0.99


def test_only_fluid_rows_and_isolated_particle():
    x, y, period = hexagonal(8, 6)
    x = np.append(x, 100.0)  # an extra particle far away in an open box has no bonds
    y = np.append(y, 100.0)
    open_box = np.zeros(2)
    nl = build(x, y, np.zeros(2), open_box, CUT)
    p = psi6(x, y, open_box, nl.table, nl.counts, x.size, CUT)
    assert np.isnan(p[-1])
    assert psi6(x, y, open_box, nl.table, nl.counts, 10, CUT).shape == (10,)
    # In an open patch every bond still points along a lattice direction, so edges stay at 1.
    assert np.allclose(p[:-1], 1.0, atol=1e-12)
    # A square patch's edge particles have three bonds, |1 - 1 + 1| / 3; corners two, 0.
    xs, ys, _ = square(6, 6)
    nl = build(xs, ys, np.zeros(2), open_box, CUT)
    ps = psi6(xs, ys, open_box, nl.table, nl.counts, xs.size, CUT)
    edge = ((xs == 0) | (xs == 5)) ^ ((ys == 0) | (ys == 5))
    corner = ((xs == 0) | (xs == 5)) & ((ys == 0) | (ys == 5))
    assert np.allclose(ps[edge], 1 / 3, atol=1e-12)
    assert np.allclose(ps[~edge], 0.0, atol=1e-12) and corner.sum() == 4
    with pytest.raises(ValueError):
        psi6(x, y, open_box, nl.table, nl.counts, x.size + 1, CUT)
