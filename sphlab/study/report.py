"""report.md: a study's tables as markdown, rebuilt from the stored results alone.

Sections: what ran (counts, command, time), effective viscosity against f per kernel, wall
model and orientation strategy (or, in a convergence study, nu_eff / nu against dt and dx with
a verdict per scheme), numerical viscosity of the inviscid cases, every run by case with the
study's metrics, the unstable and failed runs with their reasons, and the figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..output import atomic_write
from . import figures as figs
from .frame import STATUS_ORDER, fmt, numeric, series_columns, to_markdown
from .spec import Study

TIMING = ["loop_time_s", "wall_time_s", "particle_steps_per_s"]

# Each viscosity estimate, and what it is (docs/results.md, "estimators").
ESTIMATORS = [
    ("nu_eff_ratio", "erfc fit with the no-slip plane fitted (Rayleigh); decay rate of the "
                     "amplitude after one eddy turnover (Taylor-Green)"),
    ("nu_eff_ratio_fixed_offset", "erfc fit with the no-slip plane at the wall surface"),
    ("nu_flux_ratio", "momentum flux through planes in the fluid (needs no wall position)"),
    ("nu_delta_ratio", "the paper's delta(0.01 U) at the last sample"),
]


# What the columns of the runs tables are (the estimator behind each number, and its units).
METRIC_NOTES = dict(ESTIMATORS) | {
    "wall_offset": "the free erfc fit's no-slip plane, in spacings from the wall surface",
    "nu_excess": "nu_eff - nu (free erfc fit; Taylor-Green: decay rate)",
    "nu_excess_fixed_offset": "nu_eff - nu, erfc fit with the plane at the surface",
    "nu_flux_excess": "nu_flux - nu, momentum flux estimator",
    "nu_flux_ratio_inner": "momentum flux estimator over the planes nearer the wall (by weight)",
    "nu_flux_ratio_outer": "momentum flux estimator over the planes farther out",
    "fit_rms": "rms residual of the free erfc fit, in U (above scene.fit_max_rms: not diffusive)",
    "nu_num": "inviscid cases: the viscosity whose 1-D diffusion best matches the profiles",
    "amplitude_loss_early": "Taylor-Green: amplitude lost in the first eddy turnover beyond the "
                            "run's fitted decay rate",
    "corrector_mach": "the corrector's long-wave Mach number in the kernel's weakest direction",
    "corrector_bound_fraction": "C over its linear stability bound",
    "operator_moment": "the viscous operator's discrete second moment on the run's particles "
                       "(its own zero: nu_eff / nu of a scheme with no numerical viscosity)",
    "nu_scheme_excess": "nu_eff - operator_moment x nu: the scheme's own numerical viscosity",
    "loop_time_s": "seconds in the time loop, compilation excluded",
    "wall_time_s": "seconds for the whole run, compiling included on a cold cache",
}


def _flag_column(metric: str) -> str:
    """Where a run says why it has no value of ``metric`` (nu_eff_ratio -> nu_eff_flag)."""
    return metric.replace("_ratio", "") + "_flag"


def _cell(values: pd.Series, statuses: pd.Series, flags: pd.Series | None = None) -> str:
    """mean (± std over repeats) of the finished runs, or why there is none: the estimator's
    flag (a fit that is not diffusive) or the status of the runs."""
    ok = values[statuses == "ok"].dropna()
    if ok.empty:
        said = flags[statuses == "ok"].dropna() if flags is not None else pd.Series(dtype=str)
        if not said.empty:
            return str(said.iloc[0])
        bad = statuses[statuses != "ok"]
        return bad.iloc[0] if not bad.empty else ""
    if len(ok) == 1:
        return fmt(float(ok.iloc[0]))
    return f"{ok.mean():.4g} ± {ok.std():.2g}"


def pivot_against(df: pd.DataFrame, swept: list, metric: str, x: str, missing: float = 0.0):
    """metric against x: one row per series (kernel, wall model, orientation, ...), one column
    per value of x; a circular kernel (no f) sits at ``missing``."""
    if metric not in df.columns:
        return None
    flag = _flag_column(metric)
    d = df.assign(_x=numeric(df, x, missing), _v=numeric(df, metric),
                  _f=df[flag] if flag in df.columns else None)
    has = d.groupby("case")["_v"].transform(lambda v: v.notna().any())
    d = d[has & d["status"].isin(["ok", "decoupled", "unstable", "failed"])]  # cases with it
    if not (d["status"] == "ok").any() or d.loc[d["status"] == "ok", "_v"].isna().all():
        return None
    rows = series_columns(d, swept, exclude=("seed", x)) or ["case"]
    table = {}
    for key, g in d.groupby(rows, dropna=False, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        table[key] = {f"{x.rsplit('.', 1)[-1]} = {v:g}": _cell(c["_v"], c["status"], c["_f"])
                      for v, c in g.groupby("_x", sort=True)}
    out = pd.DataFrame.from_dict(table, orient="index")
    out.index = pd.MultiIndex.from_tuples(out.index, names=rows)
    out = out.reindex(sorted(out.columns, key=lambda c: float(c.split("=")[1])), axis=1)
    return out.fillna("").reset_index()


def _stability_section(df, study: Study) -> list[str]:
    """Status over each stability map's two parameters, per case that sweeps them."""
    out = []
    names = {v: k for k, v in STATUS_ORDER.items()}
    for opts in study.figures.stability_map or []:
        if opts.x not in df.columns or opts.y not in df.columns:
            continue
        tables = []
        for case, g in df.groupby("case", sort=False):
            if g[opts.x].nunique() < 2 or g[opts.y].nunique() < 2:
                continue
            cell = g.assign(_r=g["status"].map(STATUS_ORDER).fillna(3))
            worst = cell.groupby([opts.y, opts.x], dropna=False)["_r"].max().unstack(opts.x)
            table = worst.apply(lambda col: col.map(lambda r: names.get(r, "") if r == r else ""))
            table.columns = [f"{opts.x.rsplit('.', 1)[-1]} = {fmt(c)}" for c in table.columns]
            tables += [f"### {case}", "", to_markdown(table.reset_index()), ""]
        if tables:
            out += [f"## Stability: status over {opts.x} and {opts.y}", "",
                    "The worst status of the runs in a cell (over seeds and other swept keys).",
                    ""] + tables
    return out


# A convergence verdict's two tolerances on nu_eff / nu: a limit within CONVERGENCE_TOL of 1
# (or of the operator's zero) is that value; differences within CONVERGENCE_NOISE are no change
# one seed can tell (docs/scene_size: the Rayleigh estimators' spread over three seeds is
# 0.01-0.036 nu at one size).
CONVERGENCE_TOL = 0.01
CONVERGENCE_NOISE = 0.03


def _target(value: float, zero: float | None, tol: float, word: str) -> str:
    """'to nu', 'to its operator's zero (0.97)', or 'to 1.2, not nu nor ...' (word: to, at)."""
    has_zero = zero is not None and np.isfinite(zero)
    to_nu = abs(value - 1.0) <= tol
    to_zero = has_zero and abs(value - zero) <= tol
    if to_zero and not (to_nu and abs(value - 1.0) < abs(value - zero)):
        return f"{word} its operator's zero ({zero:.4g})" + (", within 1 % of nu too" if to_nu
                                                             else "")
    if to_nu:
        return f"{word} nu"
    return f"{word} {value:.4g}, not nu" + (f" nor its operator's zero ({zero:.4g})" if has_zero
                                            else " (operator_moment not measured)")


def convergence_verdict(xs, values, zero: float | None = None, tol: float = CONVERGENCE_TOL,
                        noise: float = CONVERGENCE_NOISE):
    """What nu_eff / nu does as x -> 0, from its finished points (xs coarse to fine): a dict
    with the differences, the slope of |r - 1| over the two finest points, the limit and the
    order p where it converges (r = r0 + c x^p through the three finest points) and the
    verdict (the rule is the section's text, _CONVERGENCE_RULE)."""
    xs, r = np.asarray(xs, float), np.asarray(values, float)
    out = {"diffs": list(np.diff(r)), "slope": None, "limit": None, "order": None}
    if len(r) < 2:
        out["verdict"] = "too few finished runs"
        return out
    e = np.abs(r - 1.0)
    if e[-1] > 0 and e[-2] > 0 and xs[-2] != xs[-1]:
        out["slope"] = float(np.log(e[-2] / e[-1]) / np.log(xs[-2] / xs[-1]))
    d = np.abs(np.diff(r))
    if np.all(d <= noise):
        out["limit"] = float(r[-1])
        out["verdict"] = (f"flat (no change above the one-seed noise {noise:g}), "
                          + _target(r[-1], zero, tol, "at"))
    elif np.all(np.diff(e) > 0) and e[-1] - e[0] > noise:
        shrink = len(d) >= 2 and d[-1] < d[-2]
        out["verdict"] = ("diverges from nu: |r - 1| grows as it is refined"
                          + (" (its differences shrink: it may level off on further refinement)"
                             if shrink else ""))
    elif len(d) < 2:
        out["verdict"] = f"undetermined (two points {d[0]:.3g} apart)"
    elif np.any(np.diff(r)[1:] * np.diff(r)[:-1] < 0):
        out["verdict"] = (f"no convergence seen (the values go up and down by up to "
                          f"{d.max():.2g}: {r.min():.4g} to {r.max():.4g})")
    elif d[-1] < d[-2]:
        limit, order = _richardson(xs[-3:], r[-3:])
        out["limit"], out["order"] = limit, order
        out["verdict"] = "converges " + _target(limit, zero, tol, "to")
    elif np.all(np.diff(e) < 0):
        out["verdict"] = ("approaches nu, not yet converging (|r - 1| shrinks at every "
                          "refinement, its differences do not)")
    else:
        out["verdict"] = "no convergence seen (the differences do not shrink)"
    return out


def _richardson(xs, r) -> tuple[float, float | None]:
    """(limit, order) of r = r0 + c x^p through three points (x coarse to fine): p from the
    ratio of the two differences, solved on 0.1 <= p <= 8; differences of opposite signs (an
    oscillation) or no such p: the finest value, no order."""
    (x1, x2, x3), (r1, r2, r3) = xs, r
    d1, d2 = r1 - r2, r2 - r3
    if d1 * d2 <= 0:
        return float(r3), None
    target = d1 / d2

    def g(p):
        return (x1 ** p - x2 ** p) / (x2 ** p - x3 ** p) - target

    lo, hi = 0.1, 8.0
    if g(lo) * g(hi) > 0:
        return float(r3), None
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(lo) * g(mid) > 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    return float(r3 - d2 * x3 ** p / (x2 ** p - x3 ** p)), float(p)


_CONVERGENCE_RULE = (
    "Verdict, from the finished runs coarse to fine (r = nu_eff / nu, e = |r - 1|): **flat** "
    "when no two neighbouring values differ by more than {noise:g} (what one seed can tell "
    "apart), read at the finest value; else **diverges from nu** when e grows at every "
    "refinement, by more than {noise:g} in all; else **converges** when the last difference is "
    "smaller than the one before, to the limit r0 of r = r0 + c x^p through the three finest "
    "points (Richardson, its order p), unless the values go up and down; else **approaches "
    "nu** when e shrinks at every refinement; else **no convergence seen**. A value or limit is *nu* within {tol:g} of 1, *its "
    "operator's zero* within {tol:g} of the finest run's `operator_moment` (the viscous "
    "operator's own second moment on the run's particles, where the runs measure it). slope: "
    "the observed order of e over the two finest points, log(e2 / e3) / log(x2 / x3) "
    "(positive: the error shrinks as x^slope; negative: it grows).")


def _joined(values, digits=4) -> str:
    return " / ".join("–" if v is None or v != v else f"{v:.{digits}g}" for v in values)


def _convergence_section(df, swept, study: Study) -> list[str]:
    """nu_eff / nu against each convergence chart's x: one table per chart and flow, a row
    per scheme with its points, differences, slope, limit and verdict, then a line per scheme."""
    out, verdicts = [], {}
    for opts in study.figures.convergence or []:
        series = figs.convergence_series(df, swept, opts)
        if not series:
            continue
        sx = figs.short_x(opts.x)
        others = [k for k in figs.RESOLUTION if k != opts.x and k in df.columns]
        for panel in dict.fromkeys(s["panel"] for s in series):
            rows = []
            for s in (s for s in series if s["panel"] == panel):
                pts = s["points"]
                ok = pts[(pts["status"] == "ok") & pts["_v"].notna()]
                by_x = ok.groupby("_x", sort=True)["_v"].mean().sort_index(ascending=False)
                zero = ok.groupby("_x", sort=True)["_zero"].mean().sort_index(ascending=False)
                fine_zero = zero.iloc[-1] if len(zero) and np.isfinite(zero.iloc[-1]) else None
                v = convergence_verdict(by_x.index, by_x.values, fine_zero)
                xs_all = sorted(pts["_x"].unique(), reverse=True)
                cells = []
                for x in xs_all:
                    here = pts[pts["_x"] == x]
                    if x in by_x.index:
                        cells.append(f"{by_x[x]:.4g}")
                    else:
                        cells.append(str(here["status"].iloc[0]))
                row = {"series": s["label"], sx: _joined(xs_all)}
                for k in others:
                    vals = [numeric(pts[pts["_x"] == x], k).iloc[0] for x in xs_all]
                    row[figs.short_x(k)] = _joined(vals) if len(set(vals)) > 1 else f"{vals[0]:g}"
                row[f"{opts.metric}"] = " / ".join(cells)
                if zero.notna().any():
                    row["operator_moment"] = _joined(zero.values)
                row["differences"] = _joined(v["diffs"], 3)
                row["slope"] = "" if v["slope"] is None else f"{v['slope']:.2g}"
                row["limit"] = "" if v["limit"] is None else f"{v['limit']:.4g}"
                row["order p"] = "" if v["order"] is None else f"{v['order']:.2g}"
                row["verdict"] = v["verdict"]
                rows.append(row)
                verdicts.setdefault(s["label"], []).append(
                    f"{sx} -> 0, {panel} ({opts.metric} {row[opts.metric]} at {sx} "
                    f"{row[sx]}): {v['verdict']}")
            est = figs.ESTIMATOR_LABELS.get((panel, opts.metric), "")
            out += [f"### {panel}: {opts.metric}{' (' + est + ')' if est else ''} against {sx}",
                    "", to_markdown(pd.DataFrame(rows)), ""]
    if not out:
        return []
    head = ["## Convergence: nu_eff / nu as dt -> 0 and dx -> 0", "",
            "Each row: one scheme's points from the coarsest to the finest, with the other "
            "resolution keys at each point (a single value: fixed; lengths in the scenes' unit, "
            "the default spacing; times in unit length / U); unstable or failed runs are "
            "named in place of their value. " + _CONVERGENCE_RULE.format(tol=CONVERGENCE_TOL, noise=CONVERGENCE_NOISE),
            ""]
    tail = ["### Per scheme", ""] + [f"- **{k}**: " + "; ".join(v) for k, v in
                                     sorted(verdicts.items())] + [""]
    return head + out + tail


def _summary(df: pd.DataFrame, manifest: dict) -> list[str]:
    counts = df["status"].value_counts().to_dict() if not df.empty else {}
    wall, loop = numeric(df, "wall_time_s").sum(), numeric(df, "loop_time_s").sum()
    lines = [f"# Study `{manifest['name']}`", ""]
    if manifest.get("description"):
        lines += [manifest["description"].strip(), ""]
    lines += [
        f"- made by: `{manifest.get('command') or 'sphlab study ' + str(manifest.get('study_file'))}`",
        "- rebuilt by: `sphlab report DIR` from DIR/results.csv's sources (study.json, runs/)",
        f"- sphlab {manifest.get('sphlab_version', '?')}; {len(df)} points, "
        f"{df['run_id'].nunique() if not df.empty else 0} distinct runs; status: "
        + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())),
        f"- run time, summed over runs: {wall:.1f} s in all (compiling included), of which "
        f"{loop:.1f} s in the time loops (loop_time_s, the cost the speed tables use)",
        "",
    ]
    return lines


def _viscosity_section(df, swept, study: Study) -> list[str]:
    opts = study.figures.nu_eff_vs_f
    x = opts.x if opts else "kernel.f"
    missing = opts.missing_x if opts else 0.0
    out = []
    for metric, title in ESTIMATORS:
        table = pivot_against(df, swept, metric, x, missing)
        if table is not None:
            out += [f"### {metric}: {title}", "", to_markdown(table)]
    if out:
        out = [f"## Effective viscosity nu_eff / nu against {x}", "",
               f"Per kernel, wall model and orientation (rows) and {x} (columns; a circular "
               f"kernel counts as {missing:g}); mean ± std over seeds where repeated. Each "
               f"table is one estimator; 'not diffusive': the run's profile is no diffusion "
               f"profile, so that estimator gives no viscosity.", ""] + out
    return out


def _inviscid_section(df, swept) -> list[str]:
    if "nu_num" not in df.columns or numeric(df, "nu_num").isna().all():
        return []
    flagged = df["nu_num_flag"].notna() if "nu_num_flag" in df.columns else False
    d = df[numeric(df, "nu_num").notna() | df["status"].ne("ok") | flagged]
    d = d[d.get("viscosity.name", pd.Series("none", index=d.index)) == "none"]
    if d.empty:
        return []
    cols = ["case"] + series_columns(d, swept)
    cols = list(dict.fromkeys(cols))
    show = [c for c in cols + ["status", "nu_num", "nu_num_flag", "velocity_retention",
                               "nu_num_rms"] if c in d.columns]
    return ["## Numerical viscosity of the inviscid cases", "",
            "nu_num: the viscosity whose 1-D diffusion of the initial profile best matches the "
            "measured profiles (0 is perfect).", "", to_markdown(d[show]), ""]


def _runs_section(df, swept, study: Study) -> list[str]:
    out = ["## Runs by case", ""]
    shown = [m for m in list(study.metrics) + TIMING if m in df.columns and m in METRIC_NOTES]
    if shown:
        out += [f"- `{m}`: {METRIC_NOTES[m]}" for m in dict.fromkeys(shown)] + [""]
    for case, g in df.groupby("case", sort=False):
        keys = [c for c in series_columns(g, swept, exclude=()) if c != "case"]
        metrics = [m for m in study.metrics if m in g.columns and g[m].notna().any()]
        show = ["run_id"] + keys + ["status"] + metrics + [t for t in TIMING if t in g.columns]
        out += [f"### {case}", "", to_markdown(g[list(dict.fromkeys(show))]), ""]
    return out


def _problems_section(df) -> list[str]:
    bad = df[~df["status"].isin(["ok"])]
    if bad.empty:
        return []
    return ["## Decoupled, unstable, failed and missing runs", "",
            to_markdown(bad[["run_id", "case", "status", "reason"]]), ""]


def _warnings_section(df) -> list[str]:
    """The measures each run could not give, and why (a run's metrics.json ``warnings``)."""
    if "warnings" not in df.columns:
        return []
    said = df[df["warnings"].notna() & (df["warnings"].astype(str) != "")]
    if said.empty:
        return []
    return ["## Warnings: what the runs could not measure", "",
            to_markdown(said[["run_id", "case", "status", "warnings"]]), ""]


def _speed_section(df, swept, study: Study) -> list[str]:
    """Each chart's fronts, flow by flow (never one front over two flows' errors)."""
    out = []
    for opts in study.figures.speed_accuracy or []:
        title = f"## Pareto front: cost against |metric - {opts.target_name()}|, per flow"
        try:
            ok = figs.cost_and_error(df, opts).rename(columns={"_cost": "cost", "_err": "error"})
        except ValueError as exc:  # a target column no run recorded
            out += [title, "", f"Not drawn: {exc}.", ""]
            continue
        if ok.empty:
            continue
        keys = series_columns(ok, swept)
        show = list(dict.fromkeys(["run_id"] + keys + ["cost", "error", "particle_steps_per_s"]))
        out += [title, ""]
        for scene, sub in figs.flows(ok):
            front = sub.iloc[figs.pareto_front(sub["cost"].to_numpy(), sub["error"].to_numpy())]
            out += [f"{scene + ': ' if scene else ''}cost = {opts.cost}, error = "
                    f"|{sub['_metric'].iloc[0]} - {opts.target_name()}|; no run of the flow is "
                    "both cheaper and more accurate than these.", "",
                    to_markdown(front[[c for c in show if c in front.columns]]), ""]
    return out


def write_report(store, manifest: dict, df: pd.DataFrame) -> Path:
    """report.md and figures/ in the study directory; returns the report's path."""
    study = Study.model_validate(manifest["spec"])
    swept = manifest["swept"]
    fig_dir = store.root / "figures"
    drawn, problems = figs.draw_all(store, df, swept, study.figures, fig_dir)
    lines = _summary(df, manifest)
    if not df.empty:
        if study.figures.convergence and study.figures.nu_eff_vs_f is None:
            lines += _convergence_section(df, swept, study)  # in place of the f tables
        else:
            lines += _viscosity_section(df, swept, study)
            lines += _convergence_section(df, swept, study)
        lines += _inviscid_section(df, swept)
        lines += _stability_section(df, study)
        lines += _speed_section(df, swept, study)
        lines += _runs_section(df, swept, study)
        lines += _problems_section(df)
        lines += _warnings_section(df)
    if drawn:
        lines += ["## Figures", ""]
        for name, caption in drawn:
            lines += [f"![{name}](figures/{name})", "", f"*{caption}*", ""]
    if problems:
        lines += ["## Figures not drawn", ""] + [f"- {p}" for p in problems] + [""]
    path = store.root / "report.md"
    atomic_write(path, "\n".join(lines).rstrip() + "\n")
    return path
