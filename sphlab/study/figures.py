"""A study's figures, drawn from results.csv and the runs' stored profiles.csv alone.

    nu_eff_vs_f.png      effective viscosity nu_eff / nu against f, one line per kernel, wall
                         model and orientation strategy (paper Sec. 3.3)
    speed_accuracy.png   cost against error |metric - target| (target: a number or each run's
                         own zero), the Pareto front marked (speed_accuracy_2.png, ... for more)
    stability_map.png    run status over two swept parameters (stability_map_2.png, ... for more)
    convergence_<x>_<metric>.png
                         nu_eff / nu against dt or dx per scheme, one column of panels per
                         scene, log axes: the value (nu exact and the operator's zero drawn) and
                         its error |nu_eff / nu - 1| with the expected order's slope
    fig08_uniform.png    u(y) over time, uniform inviscid flow, one panel per wall model (Fig. 8)
    fig10_parabolic.png  u(y) at the last sample against the initial parabola (Fig. 10)
    fig12_delta_t.png    boundary-layer thickness delta(0.01 U) against t, and theory (Fig. 12)
    fig13_delta_f.png    delta at the last sample against f, and theory (Fig. 13)
    fig15_annulus.png    u_theta(r) over time, solid-body rotation dotted (Fig. 15)

Each function returns [(file name, caption)] for what it drew (nothing when the study has no
data for it), so the report lists exactly the figures that exist.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker as mticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ..diagnostics.fits import delta_thickness  # noqa: E402
from ..files import atomic_path  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from .frame import (BARE, STATUS_ORDER, _part, distinct_columns, fmt, label, short,  # noqa: E402
                    numeric, readable, series_columns)

DELTA_COEF = 3.6428  # delta(0.01 U) = 2 erfcinv(0.01) sqrt(nu t), Stokes' first problem
STATUS_STYLE = {"ok": ("o", "tab:green"), "decoupled": ("D", "tab:purple"),
                "unstable": ("X", "tab:orange"),
                "failed": ("s", "tab:red"), "missing": ("s", "lightgray")}


def _save(fig, path: Path) -> None:
    """Write the figure atomically, its legends outside the axes included whole (the layout
    engine is matplotlib's constrained layout, set where the figure is made), and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:  # .<name>.<random>.tmp.png, renamed into place
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)


def _figure(ncols=1, nrows=1, width=6.0, height=4.2, **kw):
    return plt.subplots(nrows, ncols, figsize=(width, height), layout="constrained",
                        squeeze=False, **kw)


def _used(axes, n: int) -> list:
    """The first n panels of a grid, the rest hidden; each keeps its x tick labels, so that a
    panel above an empty slot of a shared-x grid is not left without them."""
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    for ax in axes.ravel()[:n]:
        ax.xaxis.set_tick_params(labelbottom=True)
    return list(axes.ravel()[:n])


def _legend(ax, **kw) -> None:
    """The legend to the right of the axes, never over the data."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                  ncol=1 if len(handles) <= 16 else 2, **kw)


def _series_labels(df: pd.DataFrame, groups: list[str]) -> tuple[list, list[str]]:
    """(the groups of df by ``groups``, the fewest columns that tell them apart in a label)."""
    parts = list(df.groupby(groups, dropna=False, sort=True)) if groups else [((), df)]
    firsts = pd.DataFrame([sub.iloc[0] for _, sub in parts]) if groups else df.head(1)
    return parts, distinct_columns(firsts, groups) if groups else []


MARKERS = "osD^v<>ph*"


def _style(k: int) -> dict:
    """The k-th series' colour and marker: ten colours, then the next marker."""
    return {"color": plt.get_cmap("tab10")(k % 10), "marker": MARKERS[(k // 10) % len(MARKERS)]}


MAX_SERIES = 8  # more series than this in one axes: one panel per value of a column


class Encoding:
    """Colour by one column, marker by the next (or by the combinations of the rest), open or
    filled by a column of two values, when that tells every series apart; else a colour and
    marker per series."""

    def __init__(self, firsts: pd.DataFrame, cols: list[str], colour: str | None = None):
        self.cols, self.channels, self.values = [], [], []
        self.firsts = firsts
        n = {c: len({fmt(v) for v in firsts[c]}) for c in cols}
        by_n = sorted(cols, key=lambda c: (c != colour, -n[c]))
        if not by_n or n[by_n[0]] > 10:
            return
        rest = by_n[1:]
        two = sorted((c for c in rest if n[c] == 2), key=lambda c: (c != "kernel.name", -rest.index(c)))
        fill = two[:1] if len(rest) >= 2 else []  # the kernel, circular or elliptic, first
        marker = tuple(c for c in rest if c not in fill)
        channels = [(by_n[0],)] + ([marker] if marker else []) + ([tuple(fill)] if fill else [])
        values = [_in_order(firsts, ch) for ch in channels]
        if len(values) > 1 and len(values[1]) > len(MARKERS):
            return
        self.channels, self.values = channels, values
        self.cols = [c for ch in channels for c in ch]

    @staticmethod
    def _value(row, channel: tuple) -> tuple:
        return tuple(fmt(row[c]) for c in channel)

    def style(self, row, k: int) -> dict:
        if not self.cols:
            return _style(k)
        idx = [vals.index(self._value(row, ch)) for ch, vals in zip(self.channels, self.values)]
        st = {"color": plt.get_cmap("tab10")(idx[0] % 10),
              "marker": MARKERS[idx[1]] if len(idx) > 1 else "o"}
        if len(idx) > 2 and idx[2] == 1:
            st["mfc"] = "none"
        return st

    def _names(self) -> list[list[str]]:
        """Each channel's value names; where two one-column channels share a name (a case
        named after its kernel), both say which column they are, or one key entry would
        hide the other."""
        rows = [{self._value(r, ch): r for _, r in self.firsts.iterrows()} for ch in self.channels]
        names = [[_value_name(rows[j][v], ch[0]) if len(ch) == 1 else label(rows[j][v], list(ch))
                  for v in vals] for j, (ch, vals) in enumerate(zip(self.channels, self.values))]
        bare = [list(n) for n in names]
        for j, ch in enumerate(self.channels):
            others = {x for i in range(len(bare)) if i != j for x in bare[i]}
            if len(ch) == 1 and ch[0] in BARE and others & set(bare[j]):
                names[j] = [f"{short(ch[0])} {x}" for x in bare[j]]
        return names

    def key(self) -> tuple[list, list]:
        """Legend entries, a titled section per channel, each drawn with a glyph of its own:
        colour as a line swatch, marker as a grey marker, fill as a filled or open box, so that
        no entry of one channel looks like an entry of another."""
        handles, labels = [], []
        names = self._names()
        kinds = ("colour", "marker", "fill")
        for j, ch in enumerate(self.channels):
            handles.append(Line2D([], [], ls="", marker=""))
            labels.append(f"{kinds[j]}: {', '.join(short(c) for c in ch)}")
            for k in range(len(self.values[j])):
                if j == 0:
                    h = Line2D([], [], lw=3, color=plt.get_cmap("tab10")(k % 10))
                elif j == 1:
                    h = Line2D([], [], ls="", marker=MARKERS[k], color="0.35")
                else:
                    h = Patch(facecolor="none" if k else "0.35", edgecolor="0.35")
                handles.append(h)
                fill = (" (filled)" if k == 0 else " (open)") if j == 2 else ""
                labels.append(f"  {names[j][k]}{fill}")
        return handles, labels


def _in_order(firsts: pd.DataFrame, channel: tuple) -> list[tuple]:
    """A channel's values as the series list them, or in numeric order (a run without the key
    first) where the channel is one column of numbers: iterations 1, 2, 4, 8 and f 0.3 before
    0.6, however the study's cases happen to list them."""
    keys = [tuple(fmt(r[c]) for c in channel) for _, r in firsts.iterrows()]
    seen = list(dict.fromkeys(keys))
    raw = firsts[channel[0]] if len(channel) == 1 else None
    num = pd.to_numeric(raw, errors="coerce") if raw is not None else None
    names = raw is None or (num.isna() & raw.notna()).any()
    if names or raw.map(lambda v: isinstance(v, bool)).any():  # on / off keeps the study's order
        return seen
    rank = dict(zip(keys, num.fillna(-np.inf)))
    return sorted(seen, key=rank.__getitem__)


def _value_name(row, col: str) -> str:
    """A column's value as a legend entry or panel title; a run without the key says so."""
    return _part(row, col) or f"no {col.removesuffix('.name').rsplit('.', 1)[-1]}"


def _facet_column(firsts: pd.DataFrame, cols: list[str]) -> str | None:
    """The column whose values split the series into panels of at most MAX_SERIES, with the
    fewest panels (at most 6); None when one axes holds them all."""
    if len(firsts) <= MAX_SERIES:
        return None
    best = None
    for c in cols:
        sizes = firsts[c].map(fmt).value_counts()
        rank = (len(sizes), c == "case")  # a plugin or a value before the study's own cases
        if sizes.max() <= MAX_SERIES and len(sizes) <= 6 and (best is None or rank < best[0]):
            best = (rank, c)
    return best[1] if best else None


def _series_axes(df, groups, width=6.0, height=4.2, facets=True):
    """(figure, [(axes, [(series frame, style, label)])], encoding): the series of df by
    ``groups``, in panels by a facet column when there are too many for one axes."""
    parts, cols = _series_labels(df, groups)
    firsts = pd.DataFrame([sub.iloc[0] for _, sub in parts]) if parts else df.head(0)
    facet = _facet_column(firsts, cols) if facets and groups else None
    enc = Encoding(firsts, [c for c in cols if c != facet]) if groups else Encoding(firsts, [])
    values = [v for (v,) in _in_order(firsts, (facet,))] if facet else [None]
    ncols = min(len(values), 3)
    nrows = -(-len(values) // ncols)
    fig, axes = _figure(ncols, nrows, width=width if ncols == 1 else 3.6 * ncols + 2.0,
                        height=height if nrows == 1 else 3.2 * nrows, sharex=True, sharey=True)
    panels = []
    for ax, v in zip(_used(axes, len(values)), values):
        series = [(sub, enc.style(sub.iloc[0], k), label(sub.iloc[0], cols) if groups else None)
                  for k, (_, sub) in enumerate(parts)
                  if facet is None or fmt(sub.iloc[0][facet]) == v]
        if facet:
            ax.set_title(_value_name(series[0][0].iloc[0], facet), fontsize=8)
        panels.append((ax, series))
    enc.facet, enc.facet_values = facet, values
    return fig, panels, enc


def _key_legend(fig, panels, enc) -> None:
    """One legend outside the axes: the encoding's key (or a label per series), then the
    references (exact values, theory, front), each label once."""
    seen = {}
    if enc.cols:
        seen.update(zip(enc.key()[1], enc.key()[0]))
    for ax, _ in panels:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if not (enc.cols and getattr(h, "_series", False)):
                seen.setdefault(lab, h)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc="outside right upper", fontsize=7)


def _lines_by_group(ax, series, x, y, **kw):
    for sub, style, lab in series:
        g = sub.assign(_x=x[sub.index], _y=y[sub.index]).groupby("_x")["_y"]
        mean, std = g.mean(), g.std().fillna(0.0)
        cont = ax.errorbar(mean.index, mean.values, yerr=std.values, ms=4, capsize=2, label=lab,
                           **style, **kw)
        cont._series = True


def _chosen(df: pd.DataFrame, opts) -> pd.DataFrame:
    """The runs of the cases a chart is drawn from (opts.cases, names or shell patterns;
    None: every case)."""
    return _case_filter(df, opts.cases)


def _zipped_with(df: pd.DataFrame, x: pd.Series, groups: list[str]) -> list[str]:
    """The group columns that move with x one-to-one in every case (dt zipped with dx): they
    are the x axis again, not series of their own."""
    d = df.assign(_x=x.astype(str))
    out = []
    for g in groups:
        d["_g"] = d[g].astype(str)
        # the cases that sweep x decide; one that does not (WCSPH at one dx) has no say
        subs = [sub for _, sub in d.groupby("case")[["_x", "_g"]] if sub["_x"].nunique() > 1]
        if subs and all(sub.drop_duplicates().shape[0] == sub["_x"].nunique()
                        == sub["_g"].nunique() for sub in subs):
            out.append(g)
    return out


def nu_eff_vs_f(df: pd.DataFrame, swept: list, opts, out: Path) -> list:
    df = _chosen(df, opts)
    if opts.metric not in df.columns:
        return []
    ok = df[(df["status"] == "ok") & numeric(df, opts.metric).notna()]
    if ok.empty:
        return []
    x = numeric(ok, opts.x, opts.missing_x)
    groups = series_columns(ok, swept, exclude=("seed", opts.x))
    zipped = _zipped_with(ok, x, groups)
    groups = [g for g in groups if g not in zipped]
    fig, panels, enc = _series_axes(ok, groups)
    # the runs that did not finish, of the cases drawn (not an unstable run of another scene)
    bad = df[df["status"].isin(["unstable", "failed", "decoupled"]) & df["case"].isin(ok["case"])]
    ratio = "ratio" in opts.metric
    for ax, series in panels:
        _lines_by_group(ax, series, x, numeric(ok, opts.metric))
        ax.axhline(1.0 if ratio else 0.0, color="k", lw=0.8, ls="--",
                   label="exact: nu_eff = nu" if ratio else "exact: no excess")
    ax0 = panels[0][0]
    top = ax0.get_ylim()[1]
    for (ax, _), v in zip(panels, enc.facet_values):  # along the top: runs that did not finish
        b = bad if enc.facet is None or enc.facet not in bad else bad[bad[enc.facet].map(fmt) == v]
        if not b.empty:
            ax.plot(numeric(b, opts.x, opts.missing_x), np.full(len(b), top), "x",
                    color="k", label="unstable / failed / decoupled")
    xlabel = readable(opts.x)
    lacking = opts.x not in ok or ok[opts.x].isna().any()
    if opts.x not in ("kernel.f",) and opts.missing_x is not None and lacking:
        xlabel += f" (runs without it at {opts.missing_x:g})"
    for ax, _ in panels:
        ax.set_xlabel(xlabel, fontsize=8)
    ylabel = readable(opts.metric, ok["scene.name"].unique() if "scene.name" in ok else ())
    ax0.set_ylabel(ylabel)
    _key_legend(fig, panels, enc)
    _save(fig, out / "nu_eff_vs_f.png")
    return [("nu_eff_vs_f.png", f"{ylabel} against {readable(opts.x)}; dashed: "
                                "the exact value; error bars: spread over seeds")]


def pareto_front(cost: np.ndarray, error: np.ndarray) -> np.ndarray:
    """Indices of the points that no other point beats in both cost and error, by cost."""
    order = np.lexsort((error, cost))
    front, best = [], np.inf
    for i in order:
        if error[i] < best:
            front.append(i)
            best = error[i]
    return np.array(front, dtype=int)


def _plain_log_ticks(axis, lo: float | None = None, hi: float | None = None) -> None:
    """Plain-number ticks on a log axis over [lo, hi] (default: its view): 1, 2, 5 per decade,
    or, on a range under 8x where those leave one or two ticks, evenly spaced ones (0.9, 1,
    1.2, ...). matplotlib's default labels every minor tick in 10^x notation on a range of one
    or two decades, and they overlap."""
    if lo is None or hi is None:
        lo, hi = sorted(axis.get_view_interval())
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo <= 0:
        return
    if hi / lo <= 8:
        ticks = [t for t in mticker.MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
                 if lo <= t <= hi and t > 0]
        if ticks and ticks[0] > 1.5 * lo:  # 2.8 to 14 could start at 5: the cheapest unlabelled
            e = 10.0 ** math.floor(math.log10(lo))
            first = math.ceil(lo / e) * e
            if first > 1.5 * lo:  # 1.1: 2 is too far, 1.1 is not
                first = math.ceil(lo / e * 10) * e / 10
            ticks = [first] + ticks if first < ticks[0] else ticks
        axis.set_major_locator(mticker.FixedLocator(ticks))
        axis.set_minor_locator(mticker.NullLocator())
    else:
        axis.set_major_locator(mticker.LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_minor_formatter(mticker.NullFormatter())
    axis.set_major_formatter(mticker.FuncFormatter(lambda v, _: f"{v:g}"))


def flows(df: pd.DataFrame) -> list[tuple[str | None, pd.DataFrame]]:
    """(scene, its runs) per flow, in the order of first appearance; one unnamed when the
    table does not say which flow a run is."""
    if "scene.name" not in df.columns or df["scene.name"].isna().all():
        return [(None, df)]
    return [(sc, df[df["scene.name"] == sc]) for sc in dict.fromkeys(df["scene.name"].dropna())]


def _front_panel(ax, sub: pd.DataFrame, series, groups, numeric_axes) -> tuple[list, tuple]:
    """One flow's runs and its own Pareto front; returns the front's names and (front costs,
    front errors, every run's cost, every run's error) for :func:`_number_front`."""
    for part, style, lab in series:
        pts = part.loc[part.index.intersection(sub.index)]
        if pts.empty:
            continue
        h = ax.scatter(pts["_cost"], pts["_err"].clip(lower=1e-6), s=30, label=lab,
                       color=style["color"], marker=style["marker"],
                       facecolors="none" if style.get("mfc") == "none" else style["color"])
        h._series = True
    front = pareto_front(sub["_cost"].to_numpy(), sub["_err"].to_numpy())
    fc, fe = sub["_cost"].to_numpy()[front], sub["_err"].clip(lower=1e-6).to_numpy()[front]
    ax.step(fc, fe, where="post", color="k", lw=1)
    ax.scatter(fc, fe, s=FRONT_S, facecolors="none", edgecolors="k",
               label="Pareto front (numbered)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        _plain_log_ticks(axis)
    points = (fc, fe, sub["_cost"].to_numpy(), sub["_err"].clip(lower=1e-6).to_numpy())
    return _front_names(sub.iloc[front], groups, numeric_axes), points


FRONT_S = 130  # the front's circles, points^2
# Where a front number may go, as (dx, dy) directions in points: below and left of a front point
# nothing is cheaper and better (else it would be on the front), so that side is always empty.
NUMBER_SIDES = [(-0.71, -0.71), (0.0, -1.0), (-1.0, 0.0), (0.45, -0.89), (-0.89, 0.45)]


def _number_front(ax, points: tuple) -> None:
    """Number the front's points (named in the caption) where a number covers no point, no
    other number and stays inside the axes, led back to its point by a line when it had to go
    further out. Called after a draw, when the layout has fixed the axes on the canvas."""
    fc, fe, cost, err = points
    scale = ax.figure.dpi / 72.0  # pixels per point
    to_px = ax.transData.transform
    front_px, all_px = to_px(np.column_stack([fc, fe])), to_px(np.column_stack([cost, err]))
    box = ax.get_window_extent()
    r_front, r_point = 0.5 * np.sqrt(FRONT_S) * scale, 0.5 * np.sqrt(30) * scale
    # the step line, as points a pixel apart, which a number must not sit on either
    corners = np.repeat(front_px, 2, axis=0)[1:]
    corners[1::2, 1] = corners[:-1:2, 1]  # (c_k, e_k) -> (c_k+1, e_k) -> (c_k+1, e_k+1)
    line = [np.linspace(a, b, max(int(np.hypot(*(b - a))), 2)) for a, b in
            zip(corners[:-1], corners[1:])]
    all_px = np.concatenate([all_px] + line) if line else all_px
    placed = []
    for text, k in _front_groups(front_px, r_front):
        p, xy = front_px[k], (fc[k], fe[k])
        w, h = (4.0 * len(text) + 2) * scale / 2, 8.0 * scale / 2  # half sizes, fontsize 7
        # the first place, nearest first, with room; failing that the one with the most
        places = [(d, p + d * scale * np.array(u)) for d in (11, 15, 20, 26, 34, 44)
                  for u in NUMBER_SIDES]
        room = [_number_room(c, w, h, box, placed, front_px, all_px, r_front, r_point)
                for _, c in places]
        fit = [i for i, r in enumerate(room) if r > 1]
        d, c = places[fit[0] if fit else int(np.argmax(room))]
        placed.append((c, w, h))
        off = (c - p) / scale
        ax.annotate(text, xy, xytext=tuple(off),
                    textcoords="offset points", fontsize=7, ha="center", va="center",
                    arrowprops=dict(arrowstyle="-", lw=0.5, color="0.4", shrinkA=1,
                                    shrinkB=0.5 * np.sqrt(FRONT_S)) if d > 15 else None)


def _front_groups(front_px: np.ndarray, radius: float) -> list[tuple[str, int]]:
    """(number text, index of the point it sits by) for the front's points in order, runs of
    neighbours closer than a circle's radius sharing one text ("1, 2"; "3-5")."""
    runs = [[0]] if len(front_px) else []
    for k in range(1, len(front_px)):
        if np.hypot(*(front_px[k] - front_px[runs[-1][-1]])) < radius:
            runs[-1].append(k)
        else:
            runs.append([k])
    def text(run):
        a, b = run[0] + 1, run[-1] + 1
        return str(a) if a == b else f"{a}, {b}" if b == a + 1 else f"{a}-{b}"
    return [(text(run), run[-1]) for run in runs]


def _number_room(c, w, h, box, placed, front_px, all_px, r_front, r_point) -> float:
    """The room (pixels) around a number's box (centre c, half sizes w, h): its least gap to a
    point's marker and to a number placed so far; -inf outside the axes."""
    if c[0] - w < box.x0 + 2 or c[0] + w > box.x1 - 2 or c[1] - h < box.y0 + 2 \
            or c[1] + h > box.y1 - 2:
        return -np.inf
    room = np.inf
    for pts, r in ((front_px, r_front), (all_px, r_point)):
        # the distance from each point to the box, less the marker's radius
        gap = np.hypot(np.maximum(np.abs(pts[:, 0] - c[0]) - w, 0.0),
                       np.maximum(np.abs(pts[:, 1] - c[1]) - h, 0.0)) - r
        room = min(room, gap.min(initial=np.inf))
    for q, qw, qh in placed:
        room = min(room, max(abs(c[0] - q[0]) - w - qw, abs(c[1] - q[1]) - h - qh))
    return room


def cost_and_error(df: pd.DataFrame, opts) -> pd.DataFrame:
    """The finished runs of the chart's cases with a cost and an error: ``_cost``, ``_err`` =
    |metric - target| and ``_metric`` (the column the error came from: one for every flow, or
    per scene), for the figure and the report's table alike."""
    df = _chosen(df, opts)
    if opts.cost not in df.columns:
        return df.head(0)
    ok = df[df["status"] == "ok"].copy()
    scenes = ok["scene.name"] if "scene.name" in ok.columns else pd.Series(None, index=ok.index)
    ok["_metric"] = [opts.metric_of(sc) for sc in scenes]
    ok["_cost"] = numeric(ok, opts.cost)
    ok["_err"] = np.nan
    if isinstance(opts.target, str) and opts.target not in ok.columns:
        raise ValueError(f"target {opts.target!r}: no such column in results.csv")
    for name in opts.metrics():
        rows = ok["_metric"] == name
        if name in ok.columns and rows.any():
            zero = numeric(ok.loc[rows], opts.target) if isinstance(opts.target, str) \
                else opts.target
            ok.loc[rows, "_err"] = (numeric(ok.loc[rows], name) - zero).abs()
    return ok[np.isfinite(ok["_cost"]) & np.isfinite(ok["_err"]) & (ok["_cost"] > 0)]


def speed_accuracy(df: pd.DataFrame, swept: list, opts, out: Path,
                   name: str = "speed_accuracy.png") -> list:
    """Cost against error, one panel per flow with its own front: an error on one flow says
    nothing about an error on another, so no front may rank runs of two flows."""
    ok = cost_and_error(df, opts)
    if ok.empty:
        return []
    # A number with two values is a switch (a shift on or off), which the key must show; a
    # longer axis (dx, N, f) runs along a series and is named on the front.
    numeric_axes = [k for k in _numeric_axes(ok, swept) if ok[k].nunique(dropna=False) > 2]
    groups = series_columns(ok, swept, exclude=("seed", "scene.name") + tuple(numeric_axes))
    if "case" in groups and _case_told_apart(ok, groups):
        groups.remove("case")  # a series per scheme and plugins, where they name the case
    parts, cols = _series_labels(ok, groups)
    firsts = pd.DataFrame([sub.iloc[0] for _, sub in parts]) if parts else ok.head(0)
    enc = Encoding(firsts, cols, colour="scheme.name") if groups else Encoding(firsts, [])
    series = [(sub, enc.style(sub.iloc[0], k), label(sub.iloc[0], cols) if groups else None)
              for k, (_, sub) in enumerate(parts)]
    by_flow = flows(ok)
    ncols = min(len(by_flow), 3)
    nrows = -(-len(by_flow) // ncols)
    fig, axes = _figure(ncols, nrows, width=6.0 if ncols == 1 else 3.8 * ncols + 2.0,
                        height=4.2 if nrows == 1 else 3.4 * nrows)
    fronts, panels, numbered = [], [], []
    for ax, (scene, sub) in zip(_used(axes, len(by_flow)), by_flow):
        names, points = _front_panel(ax, sub, series, groups, numeric_axes)
        numbered.append((ax, points))
        listed = ", ".join(f"{k}: {n}" for k, n in enumerate(names, 1))
        fronts.append(f"{scene}: {listed}" if scene else listed)
        if scene:
            ax.set_title(scene, fontsize=9)
        ax.set_xlabel(readable(opts.cost), fontsize=8)
        ax.set_ylabel(f"error |{sub['_metric'].iloc[0]} - {opts.target_name()}|", fontsize=8)
        panels.append((ax, series))
    _key_legend(fig, panels, enc)
    fig.canvas.draw()  # the layout places the axes; the numbers are placed on it
    for ax, points in numbered:
        _number_front(ax, points)
    _save(fig, out / name)
    metric = " or ".join(opts.metrics())
    return [(name, f"{readable(opts.cost)} against |{metric} - "
                   f"{opts.target_name()}| for the runs that finished, one panel per flow; "
                   f"circled: that flow's Pareto front (no run of the flow is both cheaper "
                   f"and more accurate), cheapest first: {'; '.join(fronts)}")]


def _case_told_apart(df: pd.DataFrame, groups: list[str]) -> bool:
    """Whether the other series columns and the panel's flow name every case: a case that sets
    what no column shows (a kernel.h of 1.3) keeps its own entry in the key."""
    rest = [g for g in groups if g != "case"] + (["scene.name"] if "scene.name" in df else [])
    if not rest:
        return False
    combos = df[rest + ["case"]].astype(str).drop_duplicates()
    return not combos.duplicated(subset=rest).any()


def _front_names(front: pd.DataFrame, groups: list[str], numeric_axes: list[str]) -> list[str]:
    """Each front run by its series and its values of the numeric axes (f 0.3, dt 0.25)."""
    cols = [c for c in groups + numeric_axes if c in front.columns]
    return [label(row, cols) for _, row in front.iterrows()]


def _numeric_axes(df: pd.DataFrame, swept: list) -> list[str]:
    """Swept keys that are numbers (dx, N, f, ...): points along them share a series."""
    return [k for k in swept if k in df.columns and df[k].nunique() > 1
            and numeric(df, k).notna().sum() == df[k].notna().sum()]


def _axis(df: pd.DataFrame, col: str, missing: float) -> tuple[pd.Series, list | None]:
    """A swept column as plot positions: numbers as they are, names (orientation.name) as
    0, 1, 2, ... with their tick labels."""
    values = numeric(df, col)
    raw = df[col]
    if (values.isna() & raw.notna()).any():
        cats = sorted(raw.dropna().astype(str).unique())
        return raw.astype(str).map({c: i for i, c in enumerate(cats)}).astype(float), cats
    return values.fillna(missing), None


def _missing_at(raw: pd.Series, key: str, missing: float) -> float | None:
    """Where a map draws the runs without ``key``, when that place is no value of theirs: a
    circular kernel's f is 0 (the kernel.f axis says so), a scheme's absent N is not."""
    if key == "kernel.f" or not raw.isna().any() \
            or (numeric(raw.to_frame(), key) == missing).any():
        return None
    return missing


def _map_cases(d: pd.DataFrame, x: str, y: str) -> pd.DataFrame:
    """The cases that sweep both map axes, or else those that sweep one."""
    n = d.groupby("case")[[x, y]].transform(lambda v: v.nunique(dropna=False))
    both = d[(n[x] > 1) & (n[y] > 1)]
    return both if not both.empty else d[(n[x] > 1) | (n[y] > 1)]


def _panel_title(sub: pd.DataFrame, cols: list[str]) -> str:
    """A map panel's name: its series label, led by the cases it draws where the label does
    not already name them (a dt alone does not say which scheme's sweep it is)."""
    cases = sorted(sub["case"].astype(str).unique())
    lab = label(sub.iloc[0], cols) if cols else ""
    if not lab or not all(c in lab for c in cases):
        lab = ", ".join(cases + ([lab] if lab else []))
    return lab


# A map axis with up to this many values, none closer than the axis over this number, ticks
# each of them (a sweep's grid); else the locator's round numbers.
MAP_VALUE_TICKS = 12


def _grid_ticks(axis, values: pd.Series, missing_at: float | None = None) -> None:
    """A numeric map axis ticked at the grid's own values (N = 1, 2, 4, 8; dx = 0.5, 0.75, 1),
    or, where they would crowd, at round numbers, integers only for an integer column (never
    1.5 iterations). ``missing_at``: where the runs without the key sit, ticked "none" (a
    scheme without iterations has no N, not N = 0) unless a run has that value itself."""
    v = np.unique(values.dropna().to_numpy(float))
    span = v[-1] - v[0] if v.size else 0.0
    if 0 < v.size <= MAP_VALUE_TICKS and (v.size < 2 or np.diff(v).min() >= span / MAP_VALUE_TICKS):
        axis.set_ticks(v, ["none" if t == missing_at else f"{t:g}" for t in v], fontsize=7)
    elif v.size and np.all(v == np.round(v)):
        axis.set_major_locator(mticker.MaxNLocator(integer=True))


def stability_map(df: pd.DataFrame, swept: list, opts, out: Path, name="stability_map.png") -> list:
    if opts.x not in df.columns or opts.y not in df.columns:
        return []
    d = _map_cases(df, opts.x, opts.y)
    if d.empty:
        return []
    # the axes of the cases drawn, so that no tick names a value none of them has
    (x, xcats), (y, ycats) = _axis(d, opts.x, opts.missing), _axis(d, opts.y, opts.missing)
    d = d.assign(_x=x, _y=y)
    groups = series_columns(d, swept, exclude=("seed", opts.x, opts.y))
    zipped = _zipped_with(d, d["_x"], groups) + _zipped_with(d, d["_y"], groups)
    groups = [g for g in groups if g not in zipped]
    panels, cols = _series_labels(d, groups)
    shown = f"; the first 6 of {len(panels)} panels" if len(panels) > 6 else ""
    panels = panels[:6]
    ncols = min(len(panels), 3)
    nrows = -(-len(panels) // ncols)
    fig, axes = _figure(ncols, nrows, width=3.7 * ncols + 1.2, height=3.4 * nrows)
    names = {v: k for k, v in STATUS_ORDER.items()}
    for ax, (key, sub) in zip(_used(axes, len(panels)), panels):
        worst = sub.assign(_rank=sub["status"].map(STATUS_ORDER).fillna(3)) \
            .groupby(["_x", "_y"])["_rank"].max().reset_index()
        for rank, cell in worst.groupby("_rank"):
            marker, color = STATUS_STYLE[names[int(rank)]]
            ax.scatter(cell["_x"], cell["_y"], marker=marker, color=color, s=60,
                       label=names[int(rank)])
        for cats, col, key, axis in ((xcats, "_x", opts.x, ax.xaxis),
                                     (ycats, "_y", opts.y, ax.yaxis)):
            if cats:
                axis.set_ticks(range(len(cats)), cats, fontsize=7)
            else:
                _grid_ticks(axis, sub[col], _missing_at(sub[key], key, opts.missing))
        ax.set_xlabel(readable(opts.x), fontsize=8)
        ax.set_ylabel(readable(opts.y), fontsize=8)
        ax.set_title(_panel_title(sub, cols if groups else []), fontsize=8)
        ax.margins(0.15)
    seen = {}
    for ax in axes.ravel()[:len(panels)]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    order = sorted(seen, key=lambda k: STATUS_ORDER.get(k, 9))
    fig.legend([seen[k] for k in order], order, loc="outside right upper", fontsize=8)
    _save(fig, out / name)
    return [(name, f"status over {opts.x} and {opts.y} (the worst over seeds and other runs in a "
                   f"cell){shown}")]


# ---------------------------------------------------------------------------------------------
# convergence: nu_eff / nu against dt (fixed dx) and against dx (h / dx and the dt rule fixed)

# The resolution keys: the ones a convergence chart's x does not name are its fixed parameters
# (dt at fixed dx) or move with it (dt and h zipped with dx); the report names them.
RESOLUTION = ("scheme.dt", "scene.dx", "kernel.h")
CONVERGENCE_X = {
    "scheme.dt": ("dt", "time step dt (unit length / U)"),
    "scene.dx": ("dx", "particle spacing dx (unit length; h / dx fixed)"),
    "kernel.h": ("h", "smoothing length h (unit length)"),
}
# The operator's own zero, when the runs measure it (the viscous operator's discrete second
# moment on the run's particles: nu_eff / nu of a scheme with no numerical viscosity).
OPERATOR_ZERO = "operator_moment"
# What each scene's estimator is, for the axis that shows it (docs/metrics.md).
ESTIMATOR_LABELS = {
    ("rayleigh", "nu_eff_ratio"): "free erfc fit",
    ("rayleigh", "nu_eff_ratio_fixed_offset"): "erfc fit, plane at the wall",
    ("rayleigh", "nu_flux_ratio"): "momentum flux",
    ("rayleigh", "nu_delta_ratio"): "delta(0.01 U)",
    ("taylor_green", "nu_eff_ratio"): "decay rate after L / U",
}
PANEL = "scene.name"  # one column of panels per flow: two flows never share an axes


def _case_filter(df: pd.DataFrame, patterns) -> pd.DataFrame:
    """The runs of the cases named or matched by shell patterns (None: every case)."""
    import fnmatch

    if patterns is None:
        return df
    names = df["case"].astype(str)
    return df[names.map(lambda n: any(fnmatch.fnmatchcase(n, p) for p in patterns))]


def short_x(x: str) -> str:
    """A resolution key's short name: dt, dx, h (else the key's last part)."""
    return CONVERGENCE_X.get(x, (x.rsplit(".", 1)[-1], None))[0]


def convergence_name(opts) -> str:
    """convergence_dt_nu_eff_ratio.png: the x's short name and the metric."""
    return f"convergence_{short_x(opts.x)}_{opts.metric}.png"


def convergence_series(df: pd.DataFrame, swept: list, opts) -> list[dict]:
    """The convergence chart's data, shared with the report: one entry per panel (scene) and
    series (scheme, ...) with its points by x, coarsest first.

    Each entry: panel (the scene), label, key (the series' values), points (a frame of x,
    value, status, the operator's zero where measured, and the resolution keys), and the
    unfinished runs. Only the cases that sweep x take part (a case at one dt has no say)."""
    d = _case_filter(df, opts.cases)
    if d.empty or opts.x not in d.columns or opts.metric not in d.columns:
        return []
    d = d.assign(_x=numeric(d, opts.x), _v=numeric(d, opts.metric),
                 _zero=numeric(d, OPERATOR_ZERO))
    d = d[d["_x"].notna()]
    sweeps = d.groupby("case")["_x"].transform("nunique") > 1
    d = d[sweeps]
    if d.empty or not ((d["status"] == "ok") & d["_v"].notna()).any():
        return []
    groups = series_columns(d, swept, exclude=("seed", opts.x, PANEL))
    zipped = _zipped_with(d, d["_x"], groups)
    groups = [g for g in groups if g not in zipped and g not in RESOLUTION]
    if PANEL in d.columns:  # a flow without the metric (Taylor-Green has no flux) has no panel
        has = d.groupby(PANEL)["_v"].transform(lambda v: v.notna().any())
        d = d[has]
    panels = sorted(d[PANEL].astype(str).unique()) if PANEL in d.columns else [None]
    # a series is named by what it is (the scheme), not by its case (rayleigh_wcsph_dt), when
    # that tells the series of every panel apart
    plain = [g for g in groups if g != "case"]

    def n_series(cols):
        subs = [d if p is None else d[d[PANEL].astype(str) == p] for p in panels]
        return [sub[cols].astype(str).drop_duplicates().shape[0] for sub in subs]

    if plain and n_series(plain) == n_series(groups):
        groups = plain
    out = []
    for panel in panels:
        dp = d if panel is None else d[d[PANEL].astype(str) == panel]
        parts, cols = _series_labels(dp, groups)
        for key, sub in parts:
            pts = sub.sort_values("_x", ascending=False, kind="stable")
            out.append({"panel": panel, "label": label(sub.iloc[0], cols) if groups else
                        str(sub.iloc[0].get("case", "")),
                        "key": key if isinstance(key, tuple) else (key,), "points": pts})
    return out


def _series_colours(series: list[dict]) -> dict:
    """One colour and marker per series label, the same in every panel and every chart."""
    labels = sorted({s["label"] for s in series})
    return {lab: _style(k) for k, lab in enumerate(labels)}


def convergence(df: pd.DataFrame, swept: list, opts, out: Path, name: str | None = None) -> list:
    series = convergence_series(df, swept, opts)
    if not series:
        return []
    name = name or convergence_name(opts)
    sx, xlabel = short_x(opts.x), CONVERGENCE_X.get(opts.x, (None, readable(opts.x)))[1]
    panels = list(dict.fromkeys(s["panel"] for s in series))
    colours = _series_colours(series)
    ncols = len(panels)
    fig, axes = _figure(ncols, 2, width=max(4.6 * ncols, 7.0), height=8.0, sharex="col")
    ylab = readable(opts.metric)
    slope_label = (f"dashed: the expected order, error ~ {sx}^{opts.order:g}, from each "
                   f"scheme's coarsest point")
    for j, panel in enumerate(panels):
        top, bottom = axes[0][j], axes[1][j]
        mine = [s for s in series if s["panel"] == panel]
        xs, vals, errs, refs_from = [], [], [], {}
        for s in mine:
            pts, st = s["points"], colours[s["label"]]
            ok = pts[(pts["status"] == "ok") & pts["_v"].notna() & (pts["_v"] > 0)]
            if not ok.empty:
                g = ok.groupby("_x", sort=True)["_v"].mean()
                top.plot(g.index, g.values, "-", ms=5, lw=1.2, label=s["label"], **st)
                err = (g - 1.0).abs().clip(lower=1e-4)
                if len(g) > 1:
                    refs_from[s["label"]] = (g.index[-1], err.values[-1], g.index[0])
                bottom.plot(err.index, err.values, "-", ms=5, lw=1.2, label=s["label"], **st)
                xs += list(g.index)
                vals += list(g.values)
                errs += list(err.values)
                z = ok.groupby("_x", sort=True)["_zero"].mean().dropna()
                if not z.empty:
                    top.plot(z.index, z.values, ":", lw=1.0, color=st["color"],
                             label="dotted: the operator's zero (operator_moment)")
                    bottom.plot(z.index, (z - 1.0).abs().clip(lower=1e-4).values, ":", lw=1.0,
                                color=st["color"], label="dotted: the operator's zero "
                                                         "(operator_moment)")
                    vals += list(z.values)
            bad = pts[pts["status"].isin(["unstable", "failed", "decoupled"])]  # not missing
            if not bad.empty:
                xs += list(bad["_x"])
                s["_bad"] = bad["_x"].to_numpy()
        for ax in (top, bottom):
            ax.set_xscale("log")
            ax.set_yscale("log")
        top.axhline(1.0, color="k", lw=0.9, ls="--", label="nu_eff = nu (exact)")
        vals = [v for v in vals if v > 0] + [1.0]
        lo, hi = min(vals) / 1.03, max(vals) * 1.03
        for s in mine:  # the runs that did not finish: along the top, at their x
            if len(s.get("_bad", [])):
                top.plot(s["_bad"], np.full(len(s["_bad"]), hi), "x", color=colours[s["label"]]
                         ["color"], ms=7, clip_on=False, label="x: unstable / failed run")
        top.set_ylim(lo, hi)
        _plain_log_ticks(top.yaxis, lo, hi)
        for s in mine:  # the expected order from each series' coarsest point
            if s["label"] in refs_from:
                x0, e0, x1 = refs_from[s["label"]]
                xr = np.geomspace(x1, x0, 12)
                bottom.plot(xr, e0 * (xr / x0) ** opts.order, "--", lw=1.0,
                            color=colours[s["label"]]["color"], alpha=0.8, label=slope_label)
        if xs:
            xlo, xhi = min(xs), max(xs)
            pad = (xhi / xlo) ** 0.08 if xhi > xlo else 1.2
            bottom.set_xlim(xlo / pad, xhi * pad)
            xt = sorted(set(float(f"{v:.4g}") for v in xs))
            for ax in (top, bottom):
                if len(xt) <= 4:  # each value its tick; more: 1, 2, 5 per decade, no overlap
                    ax.xaxis.set_major_locator(mticker.FixedLocator(xt))
                    ax.xaxis.set_major_formatter(mticker.FuncFormatter(lambda v, _: f"{v:g}"))
                    ax.xaxis.set_minor_locator(mticker.NullLocator())
                else:
                    _plain_log_ticks(ax.xaxis)
        _plain_log_ticks(bottom.yaxis)
        top.set_title(str(panel) if panel is not None else "", fontsize=9)
        bottom.set_xlabel(xlabel, fontsize=8)
        top.tick_params(labelsize=7, labelbottom=True)
        bottom.tick_params(labelsize=7)
    for j, panel in enumerate(panels):
        est = ESTIMATOR_LABELS.get((panel, opts.metric))
        base = opts.metric.replace("_ratio", "").split("_fixed")[0] + " / nu"
        axes[0][j].set_ylabel(f"{base} ({est})" if est else ylab, fontsize=8)
    axes[1][0].set_ylabel(f"|{opts.metric.replace('_ratio', '')} / nu - 1|", fontsize=8)
    seen = {}
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    generic = {slope_label: Line2D([], [], ls="--", color="0.3"),
               "dotted: the operator's zero (operator_moment)": Line2D([], [], ls=":", color="0.3"),
               "x: unstable / failed run": Line2D([], [], ls="", marker="x", color="0.3")}
    seen.update({k: h for k, h in generic.items() if k in seen})
    refs = [k for k in seen if k not in colours]
    order = sorted(k for k in seen if k in colours) + refs
    fig.legend([seen[k] for k in order], order, loc="outside lower center", fontsize=7,
               ncol=2 if ncols > 1 else 1)
    _save(fig, out / name)
    where = "the scheme's dt at the case's dx" if opts.x == "scheme.dt" else \
        "h / dx and the dt rule fixed"
    return [(name, f"{ylab} against {xlabel} ({where}), one column per flow; top: the value, "
                   f"dashed nu exact; bottom: |{opts.metric} - 1| with the slope of order "
                   f"{opts.order:g}; log axes")]


# ---------------------------------------------------------------------------------------------
# profile figures (the paper's Figs. 8, 10, 12, 13, 15), from the runs' profiles.csv


def _profiles(store, rid: str) -> pd.DataFrame | None:
    path = store.run_dir(rid) / "profiles.csv"
    if not path.exists():
        return None
    prof = pd.read_csv(path)
    return prof if not prof.empty else None


def _scene(df, scene: str) -> pd.Series:
    if "scene.name" not in df.columns:
        return pd.Series(False, index=df.index)
    return df["scene.name"] == scene


def _series(df, scene: str, swept: list, opts):
    """One run per series of this scene (the lowest seed), at most opts.max_series."""
    sub = df[_scene(df, scene) & df["status"].isin(["ok", "unstable"])]
    if sub.empty:
        return [], []
    if "seed" in sub.columns:
        sub = sub.sort_values("seed", kind="stable")
    cols = series_columns(sub, swept)
    firsts = sub.groupby(cols, dropna=False, sort=False).head(1) if cols else sub.head(1)
    firsts = firsts.head(opts.max_series)
    return [row for _, row in firsts.iterrows()], distinct_columns(firsts, cols)


def _pick_times(times: np.ndarray, n: int) -> np.ndarray:
    idx = np.unique(np.round(np.linspace(0, len(times) - 1, min(n, len(times)))).astype(int))
    return times[idx]


def _evolution_panels(store, rows, cols, coord, opts, out, name, caption, solid_body=False):
    """u against the profile coordinate at a few times, one panel per series, three a row."""
    ncols = min(len(rows), 3)
    nrows = -(-len(rows) // ncols)
    fig, axes = _figure(ncols, nrows, width=3.5 * ncols + 1.4, height=3.6 * nrows, sharex=True,
                        sharey=True)
    drawn = 0
    for ax, row in zip(_used(axes, len(rows)), rows):
        prof = _profiles(store, row["run_id"])
        if prof is None:
            continue
        times = np.sort(prof["t"].unique())
        cmap = plt.get_cmap("viridis")
        picked = _pick_times(times, opts.times)
        for k, t in enumerate(picked):
            p = prof[prof["t"] == t]
            ax.plot(p["u"], p[coord], "o-", ms=2, lw=1, color=cmap(k / max(len(picked) - 1, 1)),
                    label=f"t = {t:g}")
        if solid_body:
            p0 = prof[prof["t"] == times[0]].dropna()
            r, u = p0[coord].to_numpy(), p0["u"].to_numpy()
            omega = np.trapezoid(u * r ** 2, r) / np.trapezoid(r ** 3, r)  # same angular momentum
            ax.plot(omega * r, r, ":", color="k", label="solid body")
        ax.set_title(label(row, cols) + ("" if row["status"] == "ok" else f" ({row['status']})"),
                     fontsize=8)
        ax.set_xlabel(("u_theta" if coord == "r" else "u") + " (scene units)")
        drawn += 1
    for ax in axes[:, 0]:
        ax.set_ylabel(f"{coord} (scene units)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right upper", fontsize=7)
    if not drawn:
        plt.close(fig)
        return []
    _save(fig, out / name)
    return [(name, caption)]


def fig08(store, df, swept, opts, out):
    rows, cols = _series(df, "uniform_channel", swept, opts)
    if not rows:
        return []
    return _evolution_panels(store, rows, cols, "y", opts, out, "fig08_uniform.png",
                             "uniform inviscid flow between slip plates: u(y) over time, per "
                             "wall model (paper Fig. 8)")


def fig15(store, df, swept, opts, out):
    rows, cols = _series(df, "annulus", swept, opts)
    if not rows:
        return []
    return _evolution_panels(store, rows, cols, "r", opts, out, "fig15_annulus.png",
                             "free vortex in the annulus: u_theta(r) over time; dotted: "
                             "solid-body rotation of equal angular momentum (paper Fig. 15)",
                             solid_body=True)


def fig10(store, df, swept, opts, out):
    rows, cols = _series(df, "parabolic_channel", swept, opts)
    fig, axes = _figure(width=6.0, height=4.6)
    ax = axes[0][0]
    drawn, t_last = 0, None
    for row in rows:
        prof = _profiles(store, row["run_id"])
        if prof is None:
            continue
        times = np.sort(prof["t"].unique())
        if not drawn:
            p0 = prof[prof["t"] == times[0]]
            ax.plot(p0["u"], p0["y"], "o", color="k", ms=4, label="initial")
        t_last = times[-1]
        p = prof[prof["t"] == t_last]
        ax.plot(p["u"], p["y"], "o-", ms=3, mfc="none", lw=1,
                label=f"{label(row, cols)}, t = {t_last:g}")
        drawn += 1
    if not drawn:
        plt.close(fig)
        return []
    ax.set_xlabel("u (scene units)")
    ax.set_ylabel("y (scene units)")
    _legend(ax)
    _save(fig, out / "fig10_parabolic.png")
    return [("fig10_parabolic.png", "parabolic inviscid flow: u(y) at the last sample against the "
                                    "initial profile (paper Fig. 10)")]


def _delta_series(prof: pd.DataFrame, U: float) -> tuple[np.ndarray, np.ndarray]:
    ts = np.sort(prof["t"].unique())
    ts = ts[ts > 0]
    deltas = [delta_thickness(prof.loc[prof["t"] == t, "y"], prof.loc[prof["t"] == t, "u"], U)
              for t in ts]
    return ts, np.array(deltas)


def _rayleigh_nu_u(store, row) -> tuple[float, float]:
    """nu and U of a Rayleigh run, from its stored config.yaml."""
    import yaml

    path = store.run_dir(row["run_id"]) / "config.yaml"
    cfg = yaml.safe_load(path.read_text()) if path.exists() else {}
    nu = (cfg.get("viscosity") or {}).get("nu", np.nan)
    U = (cfg.get("scene") or {}).get("u_wall", 1.0)
    return float(nu), float(U)


# The flattenings Fig. 12 compares (the paper: circular against f = 0.6), when a study sweeps f.
FIG12_F = (0.0, 0.3, 0.6)


def _fig12_series(df, swept, opts):
    """One run per scheme, h and f (f in FIG12_F; a circular kernel is f = 0), lowest seed
    first: delta(t) depends on the discretisation, not on how the runs were grouped into cases.
    Without an f axis: _series."""
    sub = df[_scene(df, "rayleigh") & (df["status"] == "ok")]
    if "kernel.f" not in sub.columns or sub.empty:
        return _series(df, "rayleigh", swept, opts)
    sub = sub.assign(f=numeric(sub, "kernel.f", 0.0))
    sub = sub[sub["f"].isin(FIG12_F)]
    if "seed" in sub.columns:
        sub = sub.sort_values("seed", kind="stable")
    cols = [c for c in ("scheme.name", "kernel.h", "f") if c in sub.columns]
    firsts = sub.groupby(cols, dropna=False, sort=True).head(1)
    return [row for _, row in firsts.iterrows()][: max(opts.max_series, 8)], cols


def fig12(store, df, swept, opts, out):
    rows, cols = _fig12_series(df, swept, opts)
    fig, axes = _figure()
    ax = axes[0][0]
    drawn, nus, t_max = 0, set(), 0.0
    for row in rows:
        prof = _profiles(store, row["run_id"])
        if prof is None:
            continue
        nu, U = _rayleigh_nu_u(store, row)
        nus.add(nu)
        ts, deltas = _delta_series(prof, U)
        ax.plot(ts, deltas, "-", ms=3, lw=1, label=label(row, cols), **_style(drawn))
        t_max = max(t_max, ts.max(initial=0.0))
        drawn += 1
    if not drawn:
        plt.close(fig)
        return []
    t = np.linspace(0, t_max, 200)
    for nu in sorted(n for n in nus if np.isfinite(n)):
        ax.plot(t, DELTA_COEF * np.sqrt(nu * t), "k-", lw=1.2,
                label=f"theory 3.6428 sqrt(nu t), nu = {nu:g}")
    ax.set_xlabel("t (h / U)")
    ax.set_ylabel("delta, where u = 0.01 U (scene units)")
    _legend(ax)
    _save(fig, out / "fig12_delta_t.png")
    return [("fig12_delta_t.png", "Rayleigh flow: boundary-layer thickness delta(0.01 U) against t, "
                                  "solid: theory 3.6428 sqrt(nu t) (paper Fig. 12)")]


def _last_deltas(store, g, x):
    """(f, delta at the last sample, its theory) of each run of a series that has profiles."""
    out = []
    for _, row in g.iterrows():
        prof = _profiles(store, row["run_id"])
        if prof is None:
            continue
        nu, U = _rayleigh_nu_u(store, row)
        ts, deltas = _delta_series(prof, U)
        if len(ts):
            out.append((numeric(g.loc[[row.name]], x, 0.0).iloc[0], deltas[-1],
                        DELTA_COEF * np.sqrt(nu * ts[-1])))
    return out


def fig13(store, df, swept, opts, out, x: str = "kernel.f"):
    sub = df[_scene(df, "rayleigh") & (df["status"] == "ok")]
    if sub.empty:
        return []
    groups = series_columns(sub, swept, exclude=("seed", x))
    fig, panels, enc = _series_axes(sub, groups)
    theory = []
    for ax, series in panels:
        for g, style, lab in series:
            pts = sorted(_last_deltas(store, g, x))
            if pts:
                h, = ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", ms=4, label=lab,
                             **style)
                h._series = True
                theory += [p[2] for p in pts]
    if not theory:
        plt.close(fig)
        return []
    for ax, _ in panels:
        for d in sorted({float(f"{d:.3g}") for d in theory}):
            ax.axhline(d, color="k", lw=1.2, label=f"theory 3.6428 sqrt(nu t) = {d:.3g}")
        ax.set_xlabel(readable(x), fontsize=8)
    panels[0][0].set_ylabel("delta at the last sample (scene units)")
    _key_legend(fig, panels, enc)
    _save(fig, out / "fig13_delta_f.png")
    return [("fig13_delta_f.png", "Rayleigh flow: delta(0.01 U) at the last sample against the "
                                  "flattening f; line: theory (paper Fig. 13)")]


def draw_all(store, df: pd.DataFrame, swept: list, figures, out: Path) -> tuple[list, list]:
    """Every figure the study asks for and has data for: ([(file, caption)], [problems])."""
    drawn, problems = [], []
    jobs = [("nu_eff_vs_f", figures.nu_eff_vs_f, lambda o: nu_eff_vs_f(df, swept, o, out))]
    for k, opts in enumerate(figures.speed_accuracy or []):
        name = "speed_accuracy.png" if k == 0 else f"speed_accuracy_{k + 1}.png"
        jobs.append(("speed_accuracy", opts,
                     lambda o, name=name: speed_accuracy(df, swept, o, out, name)))
    for k, opts in enumerate(figures.stability_map or []):
        name = "stability_map.png" if k == 0 else f"stability_map_{k + 1}.png"
        jobs.append(("stability_map", opts,
                     lambda o, name=name: stability_map(df, swept, o, out, name)))
    names = [convergence_name(o) for o in figures.convergence or []]
    for k, opts in enumerate(figures.convergence or []):
        name = names[k] if names.count(names[k]) == 1 else \
            names[k].replace(".png", f"_{k + 1}.png")
        jobs.append(("convergence", opts, lambda o, name=name: convergence(df, swept, o, out, name)))
    for fn in (fig08, fig10, fig12, fig13, fig15):
        jobs.append(("profiles", figures.profiles, lambda o, fn=fn: fn(store, df, swept, o, out)))
    for name, opts, job in jobs:
        if opts is None or df.empty:
            continue
        try:
            drawn += job(opts)
        except Exception as exc:  # a figure is never worth the report
            problems.append(f"{name}: {type(exc).__name__}: {exc}")
        finally:
            plt.close("all")
    return drawn, problems
