"""Taylor-Green without artefacts: the glass start (a lattice displaced by glass_jitter, then
the scheme's own relaxation at rest) and the decay measures read against the run's own rate
(amplitude_loss_early against b_fit, the rate per window of the fit)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.registry import registry
from sphlab.run import simulate
from sphlab.scenes.base import RunRecord, start_jitter
from sphlab.scenes.taylor_green import TaylorGreen, TaylorGreenParams

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
QUIET = ["run.snapshots=0", "run.figures=false"]
L, NU = 50.0, 0.5
TIMES = np.arange(0.0, 251.0, 5.0)


def samples(amplitude, L=L, times=TIMES):
    """Profiles A(t) sin(k y) on the bins of a box of side L, for a given A(t)."""
    k = 2 * np.pi / L
    y = np.arange(0.5, L, 1.0)
    return [(t, y, amplitude(t) * np.sin(k * y)) for t in times]


def rate(nu, L=L):
    return 8 * np.pi ** 2 * nu / L ** 2


def measure(amplitude, nu=NU, **params):
    return TaylorGreen(TaylorGreenParams(**params)).measure(RunRecord(samples(amplitude), nu))


# ---------------------------------------------------------------------------------------------
# The measures, on synthetic decays with a known answer (no run: an independent check)


def test_early_loss_is_read_against_the_fitted_rate_not_the_nominal_one():
    """An exact exponential at 1.5 nu from A(0) = 1: nothing is lost beyond the run's own rate,
    though the nominal rate would call 1 - e^(-0.5 b L/U) = 32 % of it lost."""
    b = rate(1.5 * NU)
    m = measure(lambda t: np.exp(-b * t))
    assert m["nu_eff_ratio"] == pytest.approx(1.5, rel=1e-9)
    assert m["amplitude_loss_early"] == pytest.approx(0.0, abs=1e-9)
    assert m["amplitude_intercept"] == pytest.approx(1.0, rel=1e-9)
    nominal = 1 - np.exp(-(b - rate(NU)) * L)
    assert nominal > 0.3  # what the old definition (the nominal nu) reported


def test_early_loss_is_the_transient_alone():
    """A step loss of 30 % at t = 5, then the exact exponential at 1.5 nu: the loss is the 30 %
    (the rate is not counted in it), and equals 1 - the intercept."""
    b = rate(1.5 * NU)
    m = measure(lambda t: (1.0 if t < 5 else 0.7) * np.exp(-b * t))
    assert m["amplitude_loss_early"] == pytest.approx(0.3, rel=1e-9)
    assert m["amplitude_intercept"] == pytest.approx(0.7, rel=1e-9)
    assert m["nu_eff_ratio"] == pytest.approx(1.5, rel=1e-9)


def test_the_rate_per_window_is_one_rate_for_an_exponential_decay():
    m = measure(lambda t: 0.9 * np.exp(-rate(1.2 * NU) * t))
    assert m["nu_decay_early"] == pytest.approx(1.2 * NU, rel=1e-9)
    assert m["nu_decay_late"] == pytest.approx(1.2 * NU, rel=1e-9)
    assert m["nu_decay"] == pytest.approx(1.2 * NU, rel=1e-9)


def test_a_two_rate_decay_shows_each_rate_in_its_window():
    """The decay rate changes from 1.6 nu to 1.1 nu halfway through the fit window (t = L/U =
    50 .. 250, every sample above fit_min_amplitude A(0)): each half reads its own rate
    exactly, the single fit one in between, and the log departs from a line."""
    b1, b2 = rate(1.6 * NU), rate(1.1 * NU)
    m = measure(lambda t: np.exp(-b1 * min(t, 150.0) - b2 * max(t - 150.0, 0.0)),
                fit_min_amplitude=0.001)
    assert m["decay_fit_until"] == 250.0
    assert m["nu_decay_early"] == pytest.approx(1.6 * NU, rel=1e-9)
    assert m["nu_decay_late"] == pytest.approx(1.1 * NU, rel=1e-9)
    assert 1.1 * NU < m["nu_decay"] < 1.6 * NU
    assert m["decay_fit_rms"] > 0.05  # one line does not hold it: nu_eff is not given
    assert m["nu_eff"] is None and m["nu_eff_flag"] == "not exponential"


def test_a_fit_window_too_short_for_its_halves_says_so():
    """A fit window of 3-4 samples has a single fit but no half with 3 samples: no per-window
    rates, a warning for each, and the single fit still there."""
    m = TaylorGreen(TaylorGreenParams()).measure(
        RunRecord(samples(lambda t: np.exp(-rate(NU) * t), times=np.arange(0.0, 66.0, 5.0)), NU))
    assert m["nu_eff_ratio"] == pytest.approx(1.0, rel=1e-9)
    assert "nu_decay_early" not in m and "nu_decay_late" not in m
    assert any("no nu_decay_early" in w for w in m["warnings"])
    assert any("no nu_decay_late" in w for w in m["warnings"])


def test_no_early_loss_without_a_decay_fit():
    """The loss is read against the fitted rate: samples that reach L/U but leave fewer than 3
    for the fit give neither, and say why."""
    m = TaylorGreen(TaylorGreenParams()).measure(
        RunRecord(samples(lambda t: np.exp(-rate(NU) * t), times=np.arange(0.0, 56.0, 5.0)), NU))
    assert "amplitude_loss_early" not in m and "nu_eff" not in m
    assert any("no amplitude_loss_early" in w and "no decay fit" in w for w in m["warnings"])


# ---------------------------------------------------------------------------------------------
# The glass start


def test_glass_is_taylor_greens_default_start_and_displaces_the_lattice_by_glass_jitter():
    prm = TaylorGreenParams(length=20.0)
    assert prm.start == "glass" and start_jitter(prm) == prm.glass_jitter == 0.45
    lattice = TaylorGreenParams(length=20.0, start="lattice", jitter=0.05)
    assert start_jitter(lattice) == 0.05
    kernel = registry("kernel").get("m4")()
    for params, jit in ((prm, 0.45), (lattice, 0.05)):
        p, nf, _ = TaylorGreen(params).build(kernel, np.random.default_rng(0))
        # each particle's displacement from its lattice site (x + 1/2, y + 1/2 of the cell)
        i = np.arange(nf)
        sx = (i // 20 + 0.5, i % 20 + 0.5)  # square_lattice: meshgrid "ij", raveled
        d = [np.abs((c - s0 + 10.0) % 20.0 - 10.0) for c, s0 in zip((p.x[:nf], p.y[:nf]), sx)]
        assert max(d[0].max(), d[1].max()) <= jit + 1e-12
        assert max(d[0].max(), d[1].max()) > 0.9 * jit  # uniform in [-jit, jit]: it gets there


def test_a_glass_start_is_relaxed_and_disordered_and_loses_less_early():
    """Density homogenisation in a 20 x 20 box at Re = 100 (nu = 0.2), dt = 0.1, M4 at h = dx,
    seed 0, three eddy turnovers. From a glass the relaxed start is disordered (|psi_6| near
    the random-bond value ~0.4, measured 0.36; a square lattice's is ~0, measured 0.02) and
    homogeneous (mean density error after relax_steps, measured 4e-3 at L = 50), and the
    early transient is mostly gone: amplitude_intercept 0.81 against the lattice's 0.61
    (seeds 0-3: glass 0.78-1.04, lattice 0.61-0.62; at L = 50, seed 0: glass 1.04, lattice
    0.84)."""
    over = [*QUIET, "scene.length=20", "viscosity.nu=0.2", "run.t_end=60",
            "run.sample_every=2"]
    runs = {start: simulate(load_config(str(CONFIGS / "taylor_green.yaml"),
                                        [*over, f"scene.start={start}"]))
            for start in ("glass", "lattice")}
    g, lat = runs["glass"].metrics, runs["lattice"].metrics
    assert g["status"] == "ok" and lat["status"] == "ok", (g["status_reason"],
                                                           lat["status_reason"])
    assert 0.25 < g["psi6_initial"] < 0.5, g["psi6_initial"]
    assert lat["psi6_initial"] < 0.1, lat["psi6_initial"]
    assert runs["glass"].timeseries[0]["density_error"] < 1e-2
    assert g["amplitude_intercept"] > 0.75, g["amplitude_intercept"]
    assert g["amplitude_intercept"] > lat["amplitude_intercept"] + 0.1, (
        g["amplitude_intercept"], lat["amplitude_intercept"])
    assert g["amplitude_loss_early"] < lat["amplitude_loss_early"] - 0.1
