"""Every study figure, drawn from the shipped studies' committed results (docs/*/results.csv),
is readable: no text past the figure's edge, no two texts on top of each other, no legend over
a data point, no legend label twice. The geometry is matplotlib's own (window extents after a
draw), independent of how the figures place things.

The profile figures need each run's profiles.csv, which docs/ does not keep: they are drawn
from synthetic profiles (erfc, parabola, free vortex) for every run of each table, so that
they have the studies' shapes and numbers of series.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest
import yaml
from matplotlib.collections import PathCollection
from matplotlib.lines import Line2D
from matplotlib.text import Text
from scipy.special import erfc

from sphlab.study import figures as figs
from sphlab.study import sweep
from sphlab.study.spec import load_study
from sphlab.study.store import Store

REPO = Path(__file__).resolve().parents[1]
STUDIES = sorted(p.parent.name for p in (REPO / "docs").glob("*/results.csv"))


def _undrawn_tick_labels(fig) -> set:
    """Tick labels outside the view limits: matplotlib keeps but does not draw them."""
    out = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            tol = 1e-9 * max(abs(lo), abs(hi), 1e-300)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                loc = tick.get_loc()
                if loc is None or not lo - tol <= loc <= hi + tol:
                    out.update((tick.label1, tick.label2))
    return out


def _texts(fig):
    """Every drawn text and its box on the canvas."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    hidden = _undrawn_tick_labels(fig)
    out = []
    for t in fig.findobj(Text):
        if t in hidden or not t.get_text().strip() or not t.get_visible():
            continue
        if t.axes is not None and not t.axes.get_visible():
            continue
        # a text's own box (an annotation's extent would include its leader line)
        out.append((t, Text.get_window_extent(t, r)))
    return out, r


def _points(fig, axes=None):
    """Every data point in display coordinates (lines' vertices, scatter offsets), of ``axes``
    (default: every axes of the figure)."""
    pts = []
    for ax in fig.axes if axes is None else axes:
        if not ax.get_visible():
            continue
        for line in ax.get_lines():
            if line.get_visible() and line.get_marker() not in ("None", None, ""):
                xy = np.column_stack(line.get_data()).astype(float)
                pts.append(line.get_transform().transform(xy))
        for coll in ax.collections:
            if isinstance(coll, PathCollection) and coll.get_visible() and len(coll.get_offsets()):
                pts.append(coll.get_offset_transform().transform(coll.get_offsets()))
    return np.concatenate(pts) if pts else np.empty((0, 2))


def layout_problems(fig) -> list[str]:
    texts, r = _texts(fig)
    W, H = fig.bbox.width, fig.bbox.height
    problems = []
    for t, bb in texts:
        if bb.x0 < -0.5 or bb.y0 < -0.5 or bb.x1 > W + 0.5 or bb.y1 > H + 0.5:
            problems.append(f"clipped by the figure edge: {t.get_text()!r}")
    for (a, ba), (b, bb) in itertools.combinations(texts, 2):
        if ba.shrunk(0.95, 0.9).overlaps(bb.shrunk(0.95, 0.9)):
            problems.append(f"texts overlap: {a.get_text()!r} and {b.get_text()!r}")
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()] + list(fig.legends)
    pts = _points(fig)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    problems += _annotation_problems(fig, r) + _tickless_panels(fig)
    for leg in legends:
        bb = leg.get_window_extent(r)
        inside = (pts[:, 0] > bb.x0) & (pts[:, 0] < bb.x1) & (pts[:, 1] > bb.y0) & (pts[:, 1] < bb.y1)
        if inside.any():
            problems.append(f"a legend covers {inside.sum()} data point(s)")
        labels = [t.get_text() for t in leg.get_texts()]
        dup = sorted({x for x in labels if labels.count(x) > 1})
        if dup:
            problems.append(f"legend labels twice: {dup}")
    return problems


def _annotation_problems(fig, r) -> list[str]:
    """A text placed in the data (a front's number, a note) stays inside its axes and covers
    none of that axes' points."""
    out = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        frame = ax.get_window_extent(r)
        one = _points_of(ax)
        for t in ax.texts:
            if not t.get_visible() or not t.get_text().strip():
                continue
            bb = Text.get_window_extent(t, r)
            if bb.x0 < frame.x0 - 0.5 or bb.x1 > frame.x1 + 0.5 or bb.y0 < frame.y0 - 0.5 \
                    or bb.y1 > frame.y1 + 0.5:
                out.append(f"a text in the data leaves its axes: {t.get_text()!r}")
            # the box shrunk about its centre: a point at its very edge does not count
            cx, cy, hw, hh = (bb.x0 + bb.x1) / 2, (bb.y0 + bb.y1) / 2, 0.45 * bb.width, \
                0.4 * bb.height
            inside = (abs(one[:, 0] - cx) < hw) & (abs(one[:, 1] - cy) < hh)
            if inside.any():
                out.append(f"a text in the data covers a point: {t.get_text()!r}")
    return out


def _points_of(ax) -> np.ndarray:
    pts = _points(ax.figure, [ax])
    return pts[np.all(np.isfinite(pts), axis=1)]


def _tickless_panels(fig) -> list[str]:
    """A panel without x tick labels must have a panel below it in its column that has them."""
    out = []
    panels = [a for a in fig.axes if a.get_visible() and a.get_subplotspec() is not None]
    for ax in panels:
        if any(t.get_visible() and t.get_text() for t in ax.get_xticklabels()):
            continue
        spec = ax.get_subplotspec()
        below = [a for a in panels if a.get_subplotspec().colspan == spec.colspan
                 and a.get_subplotspec().rowspan.start > spec.rowspan.start]
        if not below:
            out.append(f"a panel without x tick labels and none below it: {ax.get_title()!r}")
    return out


@pytest.fixture
def checked(monkeypatch):
    """figs._save, checking each figure before it is written; collects the problems."""
    found, save = {}, figs._save

    def checking_save(fig, path):
        found[path.name] = layout_problems(fig)
        save(fig, path)

    monkeypatch.setattr(figs, "_save", checking_save)
    return found


def _study(name):
    study, lines = load_study(REPO / "studies" / f"{name}.yaml")
    return study, sweep.swept_keys(sweep.expand(study, lines))


def _synthetic_profiles(store: Store, df: pd.DataFrame, seed=0) -> None:
    rng = np.random.default_rng(seed)
    for _, row in df.iterrows():
        scene, d = row.get("scene.name"), store.run_dir(row["run_id"])
        times = np.linspace(0, 250, 11)
        if scene == "rayleigh":
            c = np.arange(0.5, 30)
            nu = 0.15 * (1 + 0.3 * rng.random())
            u = [erfc(c / (2 * np.sqrt(nu * t))) if t else 0 * c for t in times]
        elif scene == "annulus":
            c = np.linspace(26.5, 39.5, 14)
            u = [(1 - t / 500) * 30 / c + t / 500 * c / 33 for t in times]
        elif scene in ("uniform_channel", "parabolic_channel"):
            c = np.arange(0.5, 37)
            base = np.ones_like(c) if scene == "uniform_channel" else 4 * c * (37 - c) / 37 ** 2
            u = [base * (1 - t / 1000) for t in times]
        else:
            continue
        d.mkdir(parents=True, exist_ok=True)
        coord = "r" if scene == "annulus" else "y"
        prof = pd.concat([pd.DataFrame({"t": t, coord: c, "u": ui}) for t, ui in zip(times, u)])
        prof.to_csv(d / "profiles.csv", index=False)
        (d / "config.yaml").write_text(yaml.safe_dump({"viscosity": {"nu": 0.15}}))


@pytest.mark.parametrize("name", STUDIES)
def test_study_figures_are_readable(name, tmp_path, checked):
    study, swept = _study(name)
    df = pd.read_csv(REPO / "docs" / name / "results.csv")
    store = Store(tmp_path)
    _synthetic_profiles(store, df)
    drawn, problems = figs.draw_all(store, df, swept, study.figures, tmp_path / "figures")
    assert not problems
    assert drawn, f"{name}: the study's results draw no figure"
    assert set(checked) == {f for f, _ in drawn}
    bad = {f: p for f, p in checked.items() if p}
    assert not bad, bad


def test_the_checker_finds_what_it_looks_for():
    """A figure with each fault: the test above would not pass it."""
    fig, ax = matplotlib.pyplot.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1], "o", label="a")
    ax.plot([0, 1], [1, 0], "o", label="a")
    ax.legend(loc="center")  # over the crossing: no point there, so add one
    ax.plot([0.5], [0.5], "s")
    ax.text(0.1, 0.1, "overlapping text")
    ax.text(0.12, 0.1, "overlapping text")
    fig.text(0.9, 0.5, "off the edge of the figure")
    ax.annotate("9", (1, 1), xytext=(30, 0), textcoords="offset points")  # past the frame
    ax.annotate("8", (0, 0), ha="center", va="center")  # on its point
    found = "\n".join(layout_problems(fig))
    for what in ("clipped", "texts overlap", "legend covers", "legend labels twice",
                 "leaves its axes", "covers a point"):
        assert what in found, (what, found)
    matplotlib.pyplot.close(fig)
    # an upper panel over an empty slot, with the shared x's labels hidden as by default
    fig, axes = matplotlib.pyplot.subplots(2, 2, sharex=True)
    axes[1, 1].set_visible(False)
    for a in axes.ravel():
        a.plot([0, 1], [0, 1])
    assert any("none below it" in p for p in layout_problems(fig))
    matplotlib.pyplot.close(fig)


@pytest.mark.parametrize("scene,coord", [("rayleigh", "y"), ("annulus", "r")])
def test_run_figure_is_readable_and_names_its_reference(tmp_path, monkeypatch, scene, coord):
    from matplotlib.figure import Figure

    from sphlab.figures import profile_evolution

    seen = {}

    def checking_savefig(fig, *a, **kw):
        seen["problems"] = layout_problems(fig)
        seen["labels"] = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
        seen["xlabel"] = fig.axes[0].get_xlabel()

    monkeypatch.setattr(Figure, "savefig", checking_savefig)
    monkeypatch.setattr(Path, "replace", lambda self, target: None)
    c = np.arange(0.5, 30) if coord == "y" else np.linspace(26.5, 39.5, 14)
    samples = [(t, c, erfc(c / (2 * np.sqrt(0.15 * t))) if t else 0 * c) for t in range(0, 260, 25)]
    cfg = {"scene": {"name": scene, "u_wall": 2.0}, "kernel": {"name": "m4"},
           "wall_model": {"name": "normal_only"}}
    profile_evolution(tmp_path / "p.png", samples, cfg, {"nu": 0.15, "status": "ok"}, coord)
    assert seen["problems"] == []
    ref = [lab for lab in seen["labels"] if lab.startswith(("theory", "solid body"))]
    assert len(ref) == 1, seen["labels"]  # the analytic curve, named once
    assert seen["xlabel"] == ("u / U" if coord == "y" else "u_theta / U")


def test_nu_eff_chart_marks_only_the_unfinished_runs_of_its_own_cases(tmp_path, checked):
    """An unstable uniform-flow run is no point of a Rayleigh chart (seen in the quick study)."""
    study, swept = _study("paper")
    df = pd.read_csv(REPO / "docs" / "paper" / "results.csv")
    ray = df[df["case"] == "rayleigh_f"]
    other = df[df["case"] == "uniform"].assign(status="unstable")
    opts = study.figures.nu_eff_vs_f.model_copy(update={"cases": None})
    drawn = {}
    for name, frame in (("alone", ray), ("with_other", pd.concat([ray, other]))):
        figs.nu_eff_vs_f(frame, swept, opts, tmp_path / name)
        drawn[name] = (tmp_path / name / "nu_eff_vs_f.png").read_bytes()
    assert drawn["alone"] == drawn["with_other"]


def test_a_key_names_both_columns_when_they_share_a_value_name():
    """Cases named after kernels (speed_accuracy: cases m4, elliptic, wcsph; kernels m4,
    elliptic): the colour and the marker entries would carry the same labels, and merging a
    figure's legend by label would drop the colours. Each says which column it is."""
    firsts = pd.DataFrame({"case": ["m4", "elliptic", "wcsph", "wcsph"],
                           "kernel.name": ["m4", "elliptic", "m4", "elliptic"]})
    handles, labels = figs.Encoding(firsts, ["case", "kernel.name"]).key()
    assert labels == ["colour: case", "  case m4", "  case elliptic", "  case wcsph",
                      "marker: kernel", "  kernel m4", "  kernel elliptic"]
    assert len(set(labels)) == len(labels) == len(handles)


def test_each_channel_of_a_key_has_glyphs_of_its_own():
    """colour, marker and fill: no entry of one channel drawn like an entry of another (the
    0.7.0 key drew "m4" and "axes fixed" as the same filled circle)."""
    from matplotlib.patches import Patch

    firsts = pd.DataFrame({"scheme.name": ["dh", "dh", "edac", "dh"],
                           "orientation.name": ["fixed", "shear", "fixed", "fixed"],
                           "kernel.name": ["elliptic", "elliptic", "m4", "m4"],
                           "viscosity.name": ["transformed", "transformed", "transformed", "morris"]})
    enc = figs.Encoding(firsts, list(firsts.columns), colour="scheme.name")
    assert [c[0] for c in enc.channels] == ["scheme.name", "orientation.name", "kernel.name"]
    handles, labels = enc.key()
    sections = [i for i, lab in enumerate(labels) if not lab.startswith("  ")]
    assert [labels[i].split(":")[0] for i in sections] == ["colour", "marker", "fill"]
    glyphs = []
    for a, b in zip(sections, sections[1:] + [len(labels)]):
        hs = handles[a + 1:b]
        glyphs.append({(type(h).__name__, getattr(h, "get_marker", lambda: "")(),
                        getattr(h, "get_fill", lambda: None)()) for h in hs})
    assert all(not (x & y) for x, y in itertools.combinations(glyphs, 2)), glyphs
    assert all(isinstance(h, Patch) for h in handles[sections[2] + 1:])
    styles = {enc.style(r, k)["marker"] + str(enc.style(r, k).get("mfc"))
              + str(enc.style(r, k)["color"]) for k, (_, r) in enumerate(firsts.iterrows())}
    assert len(styles) == len(firsts)  # every series told apart


def test_a_key_and_its_panels_put_numbers_in_numeric_order():
    """Series listed as the study's cases come (iterations 1, 4, 2, 8; f 0.6 before 0.3): the
    key and the panels order a column of numbers by value, a run without the key first; a
    column of names keeps the study's order."""
    firsts = pd.DataFrame({"case": ["m4", "m4", "elliptic", "m4", "edac"],
                           "scheme.iterations": [1, 4, 2, 8, np.nan]})
    _, labels = figs.Encoding(firsts, ["case", "scheme.iterations"], colour="case").key()
    assert labels == ["colour: case", "  m4", "  elliptic", "  edac", "marker: scheme.iterations",
                      "  no iterations", "  iterations 1", "  iterations 2", "  iterations 4",
                      "  iterations 8"]
    rows = [{"case": c, "kernel.f": f, "scene.dx": dx, "status": "ok", "nu_eff_ratio": 1.0}
            for c, f in (("elliptic", 0.6), ("elliptic", 0.3), ("m4", np.nan)) for dx in (0.5, 1.0)]
    rows += [{"case": f"other{k}", "kernel.f": 0.6, "scene.dx": 1.0, "status": "ok",
              "nu_eff_ratio": 1.0} for k in range(6)]  # too many series for one panel
    df = pd.DataFrame(rows)
    fig, panels, enc = figs._series_axes(df, ["case", "kernel.f"])
    assert enc.facet == "kernel.f" and enc.facet_values == ["", "0.3", "0.6"]
    assert [ax.get_title() for ax, _ in panels] == ["no f", "f 0.3", "f 0.6"]
    matplotlib.pyplot.close(fig)


def _two_flow_table() -> pd.DataFrame:
    """Two flows whose costs never overlap (a point's cost tells its flow), three schemes."""
    rows = []
    for scene, c0 in (("rayleigh", 1.0), ("taylor_green", 100.0)):
        for k, scheme in enumerate(["density_homogenization", "wcsph", "edac"]):
            for j, dt in enumerate([0.1, 0.05, 0.025]):
                rows.append({"case": f"{scene}_{scheme}", "scene.name": scene,
                             "scheme.name": scheme, "scheme.dt": dt, "status": "ok", "seed": 0,
                             "loop_time_s": c0 * (1 + k) * 2 ** j,
                             "nu_eff_ratio": 1 + 0.3 / (1 + k + j) * (1 if scene == "rayleigh" else 0.1)})
    df = pd.DataFrame(rows)
    df["run_id"] = [f"r{i:03d}" for i in range(len(df))]
    return df


def test_cost_accuracy_chart_one_flow_per_panel(tmp_path, checked, monkeypatch):
    """Each panel holds the runs of one flow, titled by it, with a front of its own."""
    from sphlab.study.spec import SpeedAccuracyFigure

    df = _two_flow_table()
    seen = {}
    save = figs._save

    def keep(fig, path):
        seen["panels"] = [(ax.get_title(), [tuple(p) for coll in ax.collections
                                            for p in np.asarray(coll.get_offsets())],
                           sum(1 for t in ax.texts if t.get_text().isdigit()))
                          for ax in fig.axes if ax.get_visible()]
        save(fig, path)

    monkeypatch.setattr(figs, "_save", keep)
    opts = SpeedAccuracyFigure(cost="loop_time_s", metric="nu_eff_ratio", target=1.0)
    drawn = figs.speed_accuracy(df, ["scheme.dt"], opts, tmp_path)
    assert drawn and not checked["speed_accuracy.png"]
    assert "rayleigh: 1:" in drawn[0][1] and "taylor_green: 1:" in drawn[0][1]
    assert [t for t, _, _ in seen["panels"]] == ["rayleigh", "taylor_green"]
    for title, points, numbered in seen["panels"]:
        flows = {"rayleigh" if c < 50 else "taylor_green" for c, _ in points}
        assert flows == {title}, (title, flows)  # no run of another flow in this panel
        own = df[df["scene.name"] == title]
        err = (own["nu_eff_ratio"] - 1).abs().to_numpy()
        assert numbered == len(figs.pareto_front(own["loop_time_s"].to_numpy(), err))


def test_cost_accuracy_chart_takes_each_flows_own_metric(tmp_path, checked, monkeypatch):
    """metric: scene -> column: each panel's errors (and its front) from its own estimator, a
    run without it is left out, and the report's front is per flow as well."""
    from sphlab.study.report import _speed_section
    from sphlab.study.spec import SpeedAccuracyFigure, Study

    df = _two_flow_table()
    tg = df["scene.name"] == "taylor_green"
    df["nu_flux_ratio"] = np.where(tg, np.nan, 3.0 - df["nu_eff_ratio"])  # Rayleigh only
    df.loc[df.index[0], "nu_flux_ratio"] = np.nan  # one Rayleigh run the flux cannot read
    seen = {}
    save = figs._save

    def keep(fig, path):
        seen["panels"] = [(ax.get_title(), ax.get_ylabel(),
                           [tuple(p) for coll in ax.collections for p in coll.get_offsets()])
                          for ax in fig.axes if ax.get_visible()]
        save(fig, path)

    monkeypatch.setattr(figs, "_save", keep)
    opts = SpeedAccuracyFigure(metric={"rayleigh": "nu_flux_ratio",
                                       "taylor_green": "nu_eff_ratio"})
    drawn = figs.speed_accuracy(df, ["scheme.dt"], opts, tmp_path)
    assert drawn and not checked["speed_accuracy.png"]
    (ray, ray_label, ray_pts), (tgt, tg_label, tg_pts) = seen["panels"]
    assert (ray, tgt) == ("rayleigh", "taylor_green")
    assert "nu_flux_ratio" in ray_label and "nu_eff_ratio" in tg_label
    flux_err = {round(e, 12) for e in (df.loc[~tg, "nu_flux_ratio"] - 1).abs().dropna()}
    assert {round(e, 12) for _, e in ray_pts} <= flux_err  # the flux's errors, not nu_eff's
    assert min(c for c, _ in ray_pts) > df.loc[df.index[0], "loop_time_s"]  # the unread run
    study = Study.model_validate({"name": "t", "base": "x.yaml",
                                  "figures": {"speed_accuracy": opts.model_dump()}})
    section = "\n".join(_speed_section(df, ["scheme.dt"], study))
    assert "rayleigh: cost = loop_time_s, error = |nu_flux_ratio - 1|" in section
    assert "taylor_green: cost = loop_time_s, error = |nu_eff_ratio - 1|" in section


@pytest.mark.parametrize("lo, hi", [(2.8, 14.0), (1.1, 8.0), (0.026, 0.15), (2.0, 15.0)])
def test_a_short_log_axis_labels_its_low_end(lo, hi):
    """Under 8x a log axis gets evenly spaced plain ticks; the lowest within 1.5x of the low end
    (2.8 to 14 s used to start at 5: the cheapest run had no tick near it), none twice."""
    fig, ax = figs.plt.subplots()
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    figs._plain_log_ticks(ax.xaxis)
    ticks = list(ax.xaxis.get_major_locator()())
    assert lo <= ticks[0] <= 1.5 * lo and ticks == sorted(set(ticks)) and max(ticks) <= hi
    labels = [ax.xaxis.get_major_formatter()(t) for t in ticks]
    assert len(set(labels)) == len(labels) and all("e" not in lab for lab in labels)
    figs.plt.close(fig)


def test_cost_accuracy_chart_measured_from_each_runs_own_zero(tmp_path, checked):
    """target: a column is each run's own zero (the viscous operator's moment M), so the error
    is |nu_eff / nu - M|, not |nu_eff / nu - 1|; a second chart beside the first (the exact
    answer) is its own file, caption and report section."""
    from sphlab.study.report import _speed_section
    from sphlab.study.spec import Study

    df = _two_flow_table()
    df["operator_moment"] = np.linspace(0.96, 1.08, len(df))
    study = Study.model_validate({"name": "t", "base": "x.yaml", "figures": {"speed_accuracy": [
        {"target": 1.0}, {"target": "operator_moment"}]}})
    exact, own = study.figures.speed_accuracy
    drawn = figs.speed_accuracy(df, ["scheme.dt"], own, tmp_path, "speed_accuracy_2.png")
    assert [f for f, _ in drawn] == ["speed_accuracy_2.png"] and not checked["speed_accuracy_2.png"]
    assert "|nu_eff_ratio - operator_moment|" in drawn[0][1]
    err = figs.cost_and_error(df, own).sort_values("run_id")["_err"].to_numpy()
    np.testing.assert_allclose(err, (df["nu_eff_ratio"] - df["operator_moment"]).abs())
    assert not np.allclose(err, figs.cost_and_error(df, exact).sort_values("run_id")["_err"])
    section = "\n".join(_speed_section(df, ["scheme.dt"], study))
    assert section.count("## Pareto front") == 2
    assert "rayleigh: cost = loop_time_s, error = |nu_eff_ratio - operator_moment|" in section
    assert "rayleigh: cost = loop_time_s, error = |nu_eff_ratio - 1|" in section
    with pytest.raises(ValueError, match="a number or a column name"):
        Study.model_validate({"name": "t", "base": "x.yaml",
                              "figures": {"speed_accuracy": {"target": " "}}})
    named = Study.model_validate({"name": "t", "base": "x.yaml", "figures": {
        "speed_accuracy": {"target": "1e-3"}}}).figures.speed_accuracy[0]
    assert named.target == 0.001  # YAML's string for 1e-3 is the number
    listed = Study.model_validate({"name": "t", "base": "x.yaml",
                                   "figures": ["speed_accuracy", "stability_map"]}).figures
    assert [o.target for o in listed.speed_accuracy] == [1.0] and len(listed.stability_map) == 1
    typo = Study.model_validate({"name": "t", "base": "x.yaml", "figures": {
        "speed_accuracy": {"target": "operator_momnet"}}})
    drawn, problems = figs.draw_all(None, df, ["scheme.dt"], typo.figures, tmp_path)
    assert drawn == [] and problems == [
        "speed_accuracy: ValueError: target 'operator_momnet': no such column in results.csv"]
    assert "Not drawn: target 'operator_momnet'" in "\n".join(
        _speed_section(df, ["scheme.dt"], typo))


def _convergence_table() -> pd.DataFrame:
    """A synthetic convergence study: two flows, three schemes, a dt sweep at dx = 1 and a dx
    sweep with dt and h zipped to it; each flow's values in a range of its own, so that a
    point tells which flow it came from."""
    rows = []
    base = {"rayleigh": 1.0, "taylor_green": 3.0}
    for scene, b in base.items():
        for k, (scheme, dt0) in enumerate([("density_homogenization", 0.25), ("wcsph", 0.02),
                                           ("edac", 0.02)]):
            for j, dt in enumerate([dt0, dt0 / 2, dt0 / 4]):
                rows.append({"case": f"{scene}_{scheme}_dt", "scene.name": scene,
                             "scheme.name": scheme, "scheme.dt": dt, "scene.dx": 1.0,
                             "kernel.h": 1.0, "status": "ok" if (k, j) != (2, 2) else "unstable",
                             "nu_eff_ratio": b + 0.1 * k + 0.2 * (dt / dt0) ** (k + 1)})
            for j, dx in enumerate([1.0, 0.75, 0.5]):
                rows.append({"case": f"{scene}_{scheme}_dx", "scene.name": scene,
                             "scheme.name": scheme, "scheme.dt": dt0 * dx, "scene.dx": dx,
                             "kernel.h": dx, "status": "ok",
                             "nu_eff_ratio": b + 0.1 * k + 0.2 * dx ** 2})
    df = pd.DataFrame(rows)
    df["operator_moment"] = np.where(df["scheme.name"] == "wcsph", 0.97, np.nan)
    df["run_id"] = [f"r{i:03d}" for i in range(len(df))]
    df["seed"] = 0
    return df


def test_convergence_chart_one_flow_per_panel(tmp_path, checked, monkeypatch):
    """The convergence chart against dt and against dx: drawn, readable, the reference slope
    and nu exact named in its legend, and no panel holding points of two flows."""
    from sphlab.study.spec import Figures

    df = _convergence_table()
    swept = ["scheme.dt", "scene.dx", "kernel.h", "seed"]
    spec = Figures.model_validate({"convergence": [
        {"x": "scheme.dt", "metric": "nu_eff_ratio", "order": 1, "cases": ["*_dt"]},
        {"x": "scene.dx", "metric": "nu_eff_ratio", "order": 2, "cases": ["*_dx"]}]})
    seen = {}
    save = figs._save

    def keep(fig, path):
        values = {}
        for ax in fig.axes:
            ys = [y for line in ax.get_lines() if line.get_label() in set(df["scheme.name"])
                  for y in np.asarray(line.get_ydata(), float)]
            values[ax] = ys
        seen[path.name] = (values, [t.get_text() for leg in fig.legends for t in leg.get_texts()],
                           [ax.get_xscale() for ax in fig.axes], len(fig.axes))
        save(fig, path)

    monkeypatch.setattr(figs, "_save", keep)
    drawn, problems = figs.draw_all(None, df, swept, spec, tmp_path)
    assert not problems
    names = {f for f, _ in drawn}
    assert names == {"convergence_dt_nu_eff_ratio.png", "convergence_dx_nu_eff_ratio.png"}
    assert not {f: p for f, p in checked.items() if p}
    for name in names:
        values, legend, scales, n_axes = seen[name]
        assert n_axes == 4  # two flows x (value, error)
        assert set(scales) == {"log"}
        assert any("expected order" in lab and "^" in lab for lab in legend)  # the slope
        assert any("operator_moment" in lab for lab in legend)  # the zero, where measured
        assert "nu_eff = nu (exact)" in legend
        assert {"density_homogenization", "edac", "wcsph"} <= set(legend)
        tops = [ax for ax in values if ax.get_yscale() == "log" and ax.get_ylabel() != ""
                or ax.get_title()]
        for ax in tops:
            ys = [y for y in values[ax] if y > 0.5]  # the value row (errors are below 0.5)
            flows = {"rayleigh" if y < 2.5 else "taylor_green" for y in ys}
            assert len(flows) <= 1, (name, ax.get_title(), flows)
            if ys and ax.get_title():
                assert flows == {ax.get_title()}
    # the data behind the chart: each series one flow, dx's zipped dt and h no series of their own
    from sphlab.study.spec import ConvergenceFigure

    series = figs.convergence_series(df, swept, ConvergenceFigure(x="scene.dx", cases=["*_dx"]))
    assert len(series) == 6
    assert all(s["points"]["scene.name"].nunique() == 1 for s in series)
    assert all(len(s["points"]) == 3 for s in series)


def test_convergence_verdicts():
    """The report's rule: flat, converges (to nu, to the operator's zero, elsewhere, with the
    Richardson limit and order), diverges, undetermined and too few points."""
    from sphlab.study.report import convergence_verdict

    dt = [0.25, 0.125, 0.0625]
    v = convergence_verdict(dt, [1.4, 1.2, 1.1])  # r = 1 + 1.6 dt: first order to nu
    assert v["verdict"] == "converges to nu"
    assert v["limit"] == pytest.approx(1.0) and v["order"] == pytest.approx(1.0, rel=1e-6)
    dx = [1.0, 0.75, 0.5]
    v = convergence_verdict(dx, [0.97 + 0.4 * x ** 2 for x in dx], zero=0.97)
    assert v["verdict"].startswith("converges to its operator's zero")
    assert v["limit"] == pytest.approx(0.97) and v["order"] == pytest.approx(2.0, rel=1e-6)
    assert convergence_verdict(dt, [1.18, 1.36, 1.51])["verdict"].startswith("diverges")
    v = convergence_verdict(dt, [0.984, 0.985, 0.983], zero=0.985)
    assert v["verdict"].startswith("flat") and "operator's zero" in v["verdict"]
    assert "not nu" in convergence_verdict(dt, [1.5, 1.3, 1.2])["verdict"]
    assert convergence_verdict(dt[:2], [1.2, 1.1])["verdict"].startswith("undetermined")
    assert convergence_verdict(dt, [1.455, 1.43, 1.363])["verdict"].startswith("approaches nu")
    assert convergence_verdict(dt, [1.163, 1.127, 1.156])["verdict"].startswith("no convergence")
    assert convergence_verdict([0.02], [1.0])["verdict"] == "too few finished runs"


def test_cost_accuracy_key_shows_a_two_valued_switch_and_not_a_case_that_is_its_flow(
        tmp_path, checked, monkeypatch):
    """A number swept over two values (a shift on or off) tells series apart, so the key must
    show it; a case that is one flow and nothing else is already the panel's title, and a
    case the other columns do not name keeps its entry."""
    from sphlab.study.spec import SpeedAccuracyFigure

    rows = []
    for scene, case, c0 in (("rayleigh", "ray", 1.0), ("taylor_green", "tg", 100.0)):
        for k, (eos, shift) in enumerate([(e, s) for e in ("linear", "tait") for s in (1.0, 0.0)]):
            rows.append({"case": case, "scene.name": scene, "scheme.name": "deltaplus",
                         "scheme.eos": eos, "scheme.shift": shift, "status": "ok", "seed": 0,
                         "loop_time_s": c0 * (1 + k), "nu_eff_ratio": 1 + 0.1 / (1 + k)})
    df = pd.DataFrame(rows)
    df["run_id"] = [f"r{i:03d}" for i in range(len(df))]
    seen = {}
    save = figs._save

    def keep(fig, path):
        seen["key"] = [t.get_text().strip() for leg in fig.legends for t in leg.get_texts()]
        save(fig, path)

    monkeypatch.setattr(figs, "_save", keep)
    drawn = figs.speed_accuracy(df, ["scheme.eos", "scheme.shift"], SpeedAccuracyFigure(), tmp_path)
    assert drawn and not checked["speed_accuracy.png"]
    key = seen["key"]
    assert "shift 0" in key and "shift 1" in key, key
    assert not {"ray", "tg"} & set(key), key  # the panels name the flows
    assert "ray" not in drawn[0][1].split("rayleigh: ", 1)[1].split(";")[0], drawn[0][1]
    # two cases of one flow that differ in what no column shows (a kernel.h set per case)
    # keep their names in the key, or their runs would look alike
    df.loc[df["case"] == "tg", "case"] = ["tg_h1", "tg_h13", "tg_h1", "tg_h13"]
    df.loc[df["case"].str.startswith("tg"), "scheme.shift"] = 1.0
    figs.speed_accuracy(df, ["scheme.eos", "scheme.shift"], SpeedAccuracyFigure(), tmp_path)
    assert {"tg_h1", "tg_h13"} <= set(seen["key"]), seen["key"]
