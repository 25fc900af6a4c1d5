"""Study files and sweep expansion, against hand-written expectations.

The expansions below are written out by hand (the full product, zipped groups, cases that add
to the study's axes, seeds innermost), so a change in the expansion order or semantics fails.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from sphlab.errors import UserError
from sphlab.study import spec, sweep
from sphlab.study.store import run_id


@pytest.fixture(autouse=True)
def _repo_root(monkeypatch):
    monkeypatch.chdir(Path(__file__).resolve().parents[1])  # base: configs/... resolves here


def points(study_text: str, tmp_path, cli_set=()):
    path = tmp_path / "s.yaml"
    path.write_text(textwrap.dedent(study_text))
    st, lines = spec.load_study(path)
    return sweep.expand(st, lines, list(cli_set))


def test_grid_zip_and_seeds_expand_in_order(tmp_path):
    pts = points("""
        name: t
        base: {scene: {name: rayleigh}}
        grid: {scheme.dt: [0.1, 0.2]}
        zip: {kernel.h: [1.0, 1.2], scene.dx: [1.0, 1.1]}
        seeds: [3, 4]
    """, tmp_path)
    expected = [
        {"scheme.dt": dt, "kernel.h": h, "scene.dx": dx, "seed": s}
        for dt in (0.1, 0.2) for h, dx in ((1.0, 1.0), (1.2, 1.1)) for s in (3, 4)
    ]
    assert [p.values for p in pts] == expected
    assert len(pts) == 8
    assert all(p.case == "t" for p in pts)
    # overrides carry the values in the order they apply: set, then the axes
    assert pts[5].overrides == ["scheme.dt=0.2", "kernel.h=1.0", "scene.dx=1.0", "seed=4"]


def test_two_zip_groups_and_a_grid_make_a_product_of_three_axes(tmp_path):
    pts = points("""
        name: t
        base: {scene: {name: rayleigh}}
        grid: {a.x: [1, 2, 3]}
        zip:
          - {b.x: [10, 20], b.y: [11, 21]}
          - {c.x: [5, 6]}
    """, tmp_path)
    assert len(pts) == 3 * 2 * 2
    assert pts[0].values == {"a.x": 1, "b.x": 10, "b.y": 11, "c.x": 5}
    assert pts[3].values == {"a.x": 1, "b.x": 20, "b.y": 21, "c.x": 6}
    assert pts[-1].values == {"a.x": 3, "b.x": 20, "b.y": 21, "c.x": 6}


def test_cases_add_to_the_study_axes_and_override_its_set(tmp_path):
    pts = points("""
        name: t
        base: configs/rayleigh.yaml
        set: {run.t_end: 5, scene.length: 6}
        grid: {scheme.dt: [0.1, 0.2]}
        repeats: 2
        cases:
          - name: a
            set: {run.t_end: 7}
          - name: b
            base: {scene: {name: annulus}}
            grid: {scheme.dt: [0.3], kernel.h: [1.0, 1.5]}
            seeds: [9]
    """, tmp_path)
    a = [p for p in pts if p.case == "a"]
    b = [p for p in pts if p.case == "b"]
    assert [p.values for p in a] == [{"scheme.dt": d, "seed": s} for d in (0.1, 0.2) for s in (0, 1)]
    assert a[0].overrides[:2] == ["run.t_end=7", "scene.length=6"]
    assert a[0].base == "configs/rayleigh.yaml"
    assert [p.values for p in b] == [{"scheme.dt": 0.3, "kernel.h": h, "seed": 9} for h in (1.0, 1.5)]
    assert b[0].base == {"scene": {"name": "annulus"}}


def test_values_round_trip_exactly_through_overrides():
    # PyYAML reads "1e-05" as a string: the override text must be written so it reads back as 1e-05
    from sphlab.config import parse_override

    for v in (1e-05, 0.1 + 0.2, 3, "yes", None, True, {"name": "elliptic", "f": 0.6}, [1, 2]):
        assert parse_override(sweep.override("k.x", v))[1] == v


def test_resolved_runs_validate_and_share_the_hash_of_equal_configs(tmp_path):
    pts = points("""
        name: t
        base: configs/rayleigh.yaml
        grid: {scheme.bound_fraction: [1, 1.0, 0.5]}
    """, tmp_path)
    runs = sweep.resolve(pts, tmp_path / "s.yaml")
    ids = [r.id for r in runs]
    assert ids[0] == ids[1] != ids[2]  # 1 and 1.0 are one float after validation
    assert runs[2].config["scheme"]["bound_fraction"] == 0.5
    assert runs[0].id == run_id(runs[0].config)


def test_a_bad_sweep_value_fails_fast_naming_file_line_key_and_run(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(textwrap.dedent("""\
        name: bad
        base: configs/rayleigh.yaml
        grid:
          kernel.h: [1.0, -1.0]
    """))
    with pytest.raises(UserError) as exc:
        sweep.load(path)
    (problem,) = exc.value.problems
    assert problem.startswith(f"{path}:4: kernel.h:")
    assert "greater than 0" in problem and "kernel.h=-1.0" in problem


def test_one_problem_shared_by_many_runs_is_reported_once(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\nbase: configs/rayleigh.yaml\nset: {kernel.hh: 1}\n"
                    "grid: {scheme.dt: [0.1, 0.2, 0.3]}\n")
    with pytest.raises(UserError) as exc:
        sweep.load(path)
    (problem,) = exc.value.problems
    assert f"{path}:3: kernel.hh: unknown key" in problem and "2 more run(s)" in problem


@pytest.mark.parametrize("text, where", [
    ("name: x\nbase: configs/rayleigh.yaml\ngird: {a.b: [1]}\n", ":3: gird: unknown key"),
    ("name: x\nbase: configs/rayleigh.yaml\nzip: {a.b: [1, 2], c.d: [1]}\n", ":3: zip"),
    ("name: x\nbase: configs/rayleigh.yaml\ngrid: {a.b: []}\n", ":3: grid"),
    ("name: x\nbase: configs/rayleigh.yaml\ngrid: {a.b: [1]}\nzip: {a.b: [2]}\n", "swept twice: a.b"),
    ("name: x\ncases:\n  - name: a\n    base: configs/rayleigh.yaml\n  - name: a\n"
     "    base: configs/rayleigh.yaml\n", "unique: a"),
    ("name: x\ncases:\n  - name: a\n    grid: {x.y: [1]}\n", "no base config"),
    ("name: x\nbase: configs/rayleigh.yaml\nseeds: [1]\nrepeats: 2\n", "not both"),
    ("name: x\nbase: configs/rayleigh.yaml\nfigures: {nu_eff_vs_f: {y: 1}}\n",
     ":3: figures.nu_eff_vs_f.y: unknown key"),
    ("name: x\ncases:\n  - name: a\n    base: configs/rayleigh.yaml\n"
     "figures: {speed_accuracy: {cases: [a, b]}}\n",
     "figures.speed_accuracy.cases: no such case: b"),
    ("name: x\nbase: configs/rayleigh.yaml\ncases:\n  - name: a\n    sett: {}\n",
     ":5: cases.0.sett: unknown key"),
])
def test_study_file_errors_name_file_line_and_key(tmp_path, text, where):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(UserError) as exc:
        spec.load_study(path)
    assert any(p.startswith(str(path)) and where in p for p in exc.value.problems), exc.value.problems


def test_cli_set_applies_last_to_every_run(tmp_path):
    pts = points("""
        name: t
        base: configs/rayleigh.yaml
        grid: {run.t_end: [1, 2]}
    """, tmp_path, cli_set=["run.t_end=9"])
    runs = sweep.resolve(pts, tmp_path / "s.yaml")
    assert [r.config["run"]["t_end"] for r in runs] == [9.0, 9.0]


@pytest.mark.parametrize("name", ["quick", "paper", "stability", "speed_accuracy", "scene_size"])
def test_shipped_studies_validate(name):
    st, runs = sweep.load(f"studies/{name}.yaml")
    assert runs and st.name == name
    assert len({r.point.label() for r in runs}) == len(runs)  # no two points alike


def test_the_elliptic_rows_of_the_paper_and_schemes_studies_validate(tmp_path):
    from sphlab.registry import registries

    if "elliptic" not in registries()["kernel"].entries:
        pytest.skip("the elliptic kernel is not installed")
    text = Path("studies/paper.yaml").read_text()
    path = tmp_path / "paper.yaml"
    path.write_text(text.replace("base: configs/", f"base: {Path.cwd()}/configs/"))
    st, runs = sweep.load(path)
    cases = {r.point.case for r in runs}
    assert {"rayleigh_f", "rayleigh_wcsph", "taylor_green_tvf"} <= cases
    f_sweep = [r for r in runs if r.point.case == "rayleigh_f"]
    assert len(f_sweep) == 10 * 5
    assert {r.config["kernel"]["f"] for r in f_sweep} == {i / 10 for i in range(10)}
    text = Path("studies/schemes.yaml").read_text()
    path = tmp_path / "schemes.yaml"
    path.write_text(text.replace("base: configs/", f"base: {Path.cwd()}/configs/"))
    _, runs = sweep.load(path)
    cases = {r.point.case for r in runs}
    assert {"parabolic_elliptic", "annulus_elliptic", "rayleigh_f_h13",
            "rayleigh_elliptic_schemes"} <= cases
    assert all(r.config["viscosity"]["name"] == "transformed" for r in f_sweep)


def test_a_whole_section_is_a_sweep_value(tmp_path):
    pts = points("""
        name: t
        base: configs/rayleigh.yaml
        set: {kernel.h: 1.1}
        grid:
          kernel: [{name: m4}, {name: m4, h: 1.2}]
    """, tmp_path)
    runs = sweep.resolve(pts, tmp_path / "s.yaml")
    # the swept section replaces the base's (and the set's) section as a whole
    assert [r.config["kernel"] for r in runs] == [{"h": 1.0, "name": "m4"}, {"h": 1.2, "name": "m4"}]
    assert runs[0].id != runs[1].id


def test_a_swept_section_names_the_leaves_its_values_set(tmp_path):
    # the report tells adaptive's two modes apart by orientation.follow, not by name alone
    pts = points("""
        name: t
        base: configs/rayleigh.yaml
        grid:
          scheme.dt: [0.25]
          orientation: [{name: fixed}, {name: adaptive, follow: gradient}]
    """, tmp_path)
    assert sweep.swept_keys(pts) == ["scheme.dt", "orientation", "orientation.name",
                                     "orientation.follow"]


def test_a_per_flow_metric_naming_a_scene_no_run_is_in_is_refused(tmp_path):
    """A misspelt scene in speed_accuracy.metric would leave that flow's panel out silently."""
    path = tmp_path / "s.yaml"
    body = ("name: x\ncases:\n  - name: ray\n    base: {root}/configs/rayleigh.yaml\n"
            "  - name: tg\n    base: {root}/configs/taylor_green.yaml\n"
            "figures:\n  speed_accuracy:\n    cases: {cases}\n"
            "    metric: {{rayleigh: nu_flux_ratio, {tg}: nu_eff_ratio}}\n")
    root = Path.cwd()
    path.write_text(body.format(root=root, cases="null", tg="taylor_gren"))
    with pytest.raises(UserError) as exc:
        sweep.load(path)
    (problem,) = exc.value.problems
    assert problem == (f"{path}:10: figures.speed_accuracy.metric: no run of the chart is in "
                       "scene 'taylor_gren'; its scenes: rayleigh, taylor_green")
    path.write_text(body.format(root=root, cases="[ray]", tg="taylor_green"))  # a case left out
    with pytest.raises(UserError, match="scene 'taylor_green'; its scenes: rayleigh$"):
        sweep.load(path)
    path.write_text(body.format(root=root, cases="null", tg="taylor_green"))
    _, runs = sweep.load(path)
    assert {r.config["scene"]["name"] for r in runs} == {"rayleigh", "taylor_green"}
    charts = ("name: x\ncases:\n  - name: ray\n    base: {root}/configs/rayleigh.yaml\n"
              "figures:\n  speed_accuracy:\n    - {{target: 1.0}}\n"
              "    - target: operator_moment\n      metric: {{raylegh: nu_flux_ratio}}\n")
    path.write_text(charts.format(root=root))  # the second of two charts, at its own line
    with pytest.raises(UserError) as exc:
        sweep.load(path)
    assert exc.value.problems == [f"{path}:9: figures.speed_accuracy.metric: no run of the "
                                  "chart is in scene 'raylegh'; its scenes: rayleigh"]
