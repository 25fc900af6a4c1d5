"""`sphlab bench`: the quick bench runs and writes its JSON, and the C reference it divides by
computes the same summation density as sphlab, both checked against an O(N^2) brute force;
the whole-step references (step_ref.c) compute sphlab's corrector iteration and WCSPH step.

Without that cross-check a fast C figure could be fast because it is wrong, and every
`ratio_to_c` would mean nothing.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from sphlab import bench, vector_check
from sphlab.cli import main

REQUIRED = {"case", "n_particles", "h_over_dx", "threads", "seconds"}


@pytest.fixture(scope="module")
def cref():
    ref, why = bench.CReference.build()
    if ref is None:
        pytest.skip(why)
    return ref


def brute_density(x, y, m, h):
    """rho_a = sum_b m_b W(|r_ab|, h) over all pairs (self included), M4 written out afresh."""
    r = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    q = r / h
    w = np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    return (w * m[None, :]).sum(axis=1) * 10 / (7 * math.pi * h * h), int((q < 2).sum())


def scattered(n, seed):
    """Uneven particles, not a lattice: clumps, empty cells, unequal masses."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.uniform(0, 25, n // 2), rng.normal(5, 1.0, n - n // 2)])
    y = np.concatenate([rng.uniform(-3, 14, n // 2), rng.normal(8, 0.7, n - n // 2)])
    return x, y, rng.uniform(0.5, 1.5, n)


@pytest.mark.parametrize("h", [1.0, 1.3])
@pytest.mark.parametrize("points", ["lattice", "scattered"])
def test_c_reference_and_sphlab_match_brute_force(cref, h, points):
    x, y, m = bench.lattice(400) if points == "lattice" else scattered(500, 3)
    exact, pairs = brute_density(x, y, m, h)
    c = cref.run(x, y, m, h, reps=1)
    s, _ = bench.sphlab_density(x, y, m, h, reps=1)
    assert np.max(np.abs(c["rho"] - exact) / exact) < 1e-12
    assert np.max(np.abs(s["rho"] - exact) / exact) < 1e-12
    assert c["pairs"] == pairs == s["pairs"]


def test_c_reference_matches_sphlab_on_the_workload(cref):
    x, y, m = bench.lattice(20_000)
    c = cref.run(x, y, m, 1.3, reps=1)
    s, _ = bench.sphlab_density(x, y, m, 1.3, reps=1)
    assert np.max(np.abs(c["rho"] - s["rho"]) / s["rho"]) < 1e-10
    assert c["pairs"] == s["pairs"]
    assert 20 < c["pairs"] / x.size < 22  # the "about 21 per particle at h/dx = 1.3"


@pytest.fixture(scope="module")
def csteps(cref):
    if not cref.has_steps:
        pytest.skip(cref.steps_why)
    return cref


def speed_diff(c, vx, vy):
    return np.max(np.hypot(c["vx"] - vx, c["vy"] - vy)) / np.max(np.hypot(vx, vy))


@pytest.mark.parametrize("h", [1.0, 1.3])
@pytest.mark.parametrize("n_iter, periodic", [(1, True), (4, True), (1, False)])
def test_c_corrector_iterations_are_sphlabs(csteps, h, periodic, n_iter):
    """step_ref.c's corrector (tentative move, density, pt, correction, v += dv) against the
    scheme's compiled iterations on the same particles, from random velocities. (Open, the
    lattice's edges are under tension, rho < rho0: in 4 iterations they move beyond the list.)"""
    scheme, st = bench.lattice_state("density_homogenization", 900, h, periodic=periodic)
    c = csteps.corrector(bench.c_inputs(scheme, st), n_iter)
    p = st.p
    vx, vy, xs, ys = p.vx.copy(), p.vy.copy(), p.x.copy(), p.y.copy()
    assert scheme.corrector_call(st, n_iter, vx, vy, xs, ys, math.inf) == n_iter
    dvx, dvy = vx - p.vx, vy - p.vy
    assert np.max(np.hypot(dvx, dvy)) > 1e-3  # the corrections are not vacuous
    assert speed_diff(c, vx, vy) < 1e-13
    assert np.max(np.hypot(c["vx"] - vx, c["vy"] - vy)) < 1e-12 * np.max(np.hypot(dvx, dvy))
    assert np.max(np.abs(c["rho"] - p.rho) / p.rho) < 1e-13
    assert c["pairs"] == st.nl.counts.sum() and c["shift"] < st.nl.rebuild_shift


@pytest.mark.parametrize("periodic", [True, False])
@pytest.mark.parametrize("h", [1.0, 1.3])
@pytest.mark.parametrize("steps", [1, 2])
def test_c_wcsph_steps_are_sphlabs(csteps, h, periodic, steps):
    """step_ref.c's kick-drift-kick (continuity + delta-SPH, Tait, pressure + Morris) against
    WCSPH.step with its defaults; the second step uses the first one's end acceleration."""
    scheme, st = bench.lattice_state("wcsph", 900, h, periodic=periodic)
    inputs = bench.c_inputs(scheme, st)
    c = csteps.wcsph(inputs, steps)
    for _ in range(steps):
        scheme.step(st)
    p, period = st.p, st.period
    dvx, dvy = p.vx - inputs["vx"], p.vy - inputs["vy"]
    assert np.max(np.hypot(dvx, dvy)) > 1e-3
    assert speed_diff(c, p.vx, p.vy) < 1e-13
    assert np.max(np.hypot(c["vx"] - p.vx, c["vy"] - p.vy)) < 1e-12 * np.max(np.hypot(dvx, dvy))
    assert np.max(np.abs(c["rho"] - p.rho) / p.rho) < 1e-13
    for k, (cx, sx) in enumerate(((c["x"], p.x), (c["y"], p.y))):
        d = cx - sx
        if period[k] > 0:  # sphlab wraps positions into the box, step_ref.c does not
            d = (d + period[k] / 2) % period[k] - period[k] / 2
        assert np.max(np.abs(d)) < 1e-12
    assert c["pairs"] == st.nl.counts.sum() and st.stats["rebuilds"] == 0


def test_the_step_references_scalar_builds_compute_the_same(csteps):
    scheme, st = bench.lattice_state("density_homogenization", 400, 1.3)
    inputs = bench.c_inputs(scheme, st)
    vec, sca = csteps.corrector(inputs, 4), csteps.corrector(inputs, 4, scalar=True)
    assert speed_diff(sca, vec["vx"], vec["vy"]) < 1e-13


def test_without_the_step_reference_the_lattice_cases_say_so(cref, monkeypatch, tmp_path):
    monkeypatch.setattr(bench, "STEP_SOURCE", tmp_path / "step_ref.c")
    ref, why = bench.CReference.build()
    assert ref is not None and not ref.has_steps and "not found" in ref.steps_why
    notes = []
    cases = bench.lattice_cases([400], [1.0], ref, True, notes)
    assert [r["case"] for r in cases] == [bench.LATTICE_CORRECTOR, bench.LATTICE_WCSPH]
    assert all("ratio_to_c" not in r and r["c_density_passes"] > 0 for r in cases)
    assert len(notes) == 1 and "skipped" in notes[0]


def test_quick_bench_writes_the_cases(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--json", str(out)]) == 0
    cases = json.loads(out.read_text())
    assert isinstance(cases, list) and cases
    names = {r["case"] for r in cases}
    assert {bench.SEARCH, bench.DENSITY, bench.STEP, bench.CORRECTOR, bench.LATTICE_CORRECTOR,
            bench.LATTICE_WCSPH} <= names
    for r in cases:
        assert REQUIRED <= r.keys(), r
        assert r["seconds"] > 0
        rate = r.get("pairs_per_s") or r.get("particle_iterations_per_s")
        assert rate and rate > 0, r
        if "ratio_to_c" in r:
            assert r["c_ref_pairs_per_s"] > 0 and r["ratio_to_c"] > 0
    for r in cases:
        if r["case"] in (bench.SEARCH, bench.DENSITY) and "c_ref_pairs" in r:
            assert r["c_ref_max_rel_diff"] < 1e-10
            assert r["c_ref_pairs"] == r["pairs"]
            assert math.isclose(r["ratio_to_c"], r["c_ref_seconds"] / r["seconds"])
    whole = [r for r in cases if r["case"] in (bench.LATTICE_CORRECTOR, bench.LATTICE_WCSPH)
             and "ratio_to_c" in r]
    for r in whole:
        assert r["c_ref_max_rel_diff"] < 1e-12 and r["c_ref_list_valid"]
        assert r["c_ref_list_entries"] == r["list_entries"]
        assert math.isclose(r["ratio_to_c"], r["c_ref_seconds"] / r["seconds"])
        assert math.isclose(r["c_density_passes"] * r["ratio_to_c"], r["c_ref_density_passes"])
    captured = capsys.readouterr()
    table = captured.out
    assert "| neighbour search + density | 10000 |" in table
    assert ("wcsph step >= 0.5 x the C step at N=99856, h/dx=1.0" in table) == bool(whole)
    # the loops vectorise where they can: 0 packed instructions in a pair loop on an AVX2
    # machine is how the loops ran up to 0.8.0 (a run-time flag in the inner loop)
    packed = re.search(r"sphlab's density loop: (\d+) packed AVX instructions", captured.err)
    assert bool(packed) == vector_check.wide_vectors(), captured.err + captured.out
    if packed:
        assert int(packed.group(1)) > 0


def test_the_packed_instruction_count_reads_only_wide_double_registers():
    asm = """
        vmulpd  %ymm1, %ymm2, %ymm3
        vfmadd231pd (%rax), %zmm0, %zmm1
        vmulsd  %xmm1, %xmm2, %xmm3
        vaddpd  %xmm1, %xmm2, %xmm3
        vaddps  %ymm1, %ymm2, %ymm3
    """
    assert vector_check.packed_count(asm) == 2
    assert vector_check.packed_count("") == 0


def test_unwritable_json_path_is_a_user_error_before_measuring(tmp_path, capsys):
    missing = tmp_path / "no-such-dir" / "bench.json"
    assert main(["bench", "--quick", "--json", str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --json") and "Traceback" not in err


def test_the_scalar_build_computes_what_the_reference_computes(cref):
    """The self-check's baseline is the same sums, only not vectorised."""
    x, y, m = scattered(500, 4)
    scalar = bench.CReference(cref._scalar, None, []).run(x, y, m, 1.3, reps=1)
    assert np.max(np.abs(scalar["rho"] - cref.run(x, y, m, 1.3, reps=1)["rho"])) < 1e-13


def test_an_untuned_reference_is_said_and_its_ratios_marked(cref, monkeypatch):
    note = cref.check_vectorised(n=2000, reps=1)
    assert cref.vector_gain > 0 and (note == "") == cref.tuned
    monkeypatch.setattr(cref, "vector_gain", 1.2)
    assert not cref.tuned
    x, y, m = bench.lattice(400)
    rec = bench._density_record(bench.DENSITY, 400, 1.0, 1, 1e-3, 4000, 1, cref.run(x, y, m, 1.0, 1),
                                1e-3, 0.0)
    assert rec["c_ref_vectorised"] is False and "1.000*" in bench._row(rec)
    monkeypatch.setattr(cref, "vector_gain", 3.0)
    rec = bench._density_record(bench.DENSITY, 400, 1.0, 1, 1e-3, 4000, 1, cref.run(x, y, m, 1.0, 1),
                                1e-3, 0.0)
    assert "*" not in bench._row(rec)


@pytest.mark.parametrize("cc, cflags, expect", [
    ("{cc} -fno-trapping-math", "", ["-fno-trapping-math"]),  # CC may carry flags
    ("{cc}", "-O1 -DEXTRA=1", ["-O1", "-DEXTRA=1"]),          # CFLAGS follow sphlab's
])
def test_cc_and_cflags_as_a_c_user_writes_them(cref, monkeypatch, cc, cflags, expect):
    compiler = cref.command[0]
    monkeypatch.setenv("CC", cc.format(cc=compiler))
    monkeypatch.setenv("CFLAGS", cflags)
    ref, why = bench.CReference.build()
    assert ref is not None, why
    cmd = ref.command
    assert cmd[0] == compiler
    last_ours = max(cmd.index(f) for f in bench.C_FLAGS)
    assert all(f in cmd for f in expect)
    if cflags:
        assert all(cmd.index(f) > last_ours for f in expect)
    x, y, m = bench.lattice(400)
    assert ref.run(x, y, m, 1.0, 1)["pairs"] > 0


@pytest.mark.parametrize("cc, message", [("no-such-cc -O2", "no-such-cc not found"),
                                          ("'unclosed", "No closing quotation")])
def test_a_cc_that_is_not_there_is_one_reason(monkeypatch, cc, message):
    monkeypatch.setenv("CC", cc)
    ref, why = bench.CReference.build()
    assert ref is None and message in why and "\n" not in why
