"""report.md: a study's tables as markdown, rebuilt from the stored results alone.

Sections: what ran (counts, command, time), effective viscosity against f per kernel, wall
model and orientation strategy, numerical viscosity of the inviscid cases, every run by case
with the study's metrics, the unstable and failed runs with their reasons, and the figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..output import atomic_write
from . import figures as figs
from .frame import STATUS_ORDER, fmt, numeric, series_columns, to_markdown
from .spec import Study

TIMING = ["wall_time_s", "compile_time_s", "particle_steps_per_s"]


def _cell(values: pd.Series, statuses: pd.Series) -> str:
    """mean (± std over repeats) of the finished runs, or the status when none finished."""
    ok = values[statuses == "ok"].dropna()
    if ok.empty:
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
    d = df.assign(_x=numeric(df, x, missing), _v=numeric(df, metric))
    has = d.groupby("case")["_v"].transform(lambda v: v.notna().any())
    d = d[has & d["status"].isin(["ok", "unstable", "failed"])]  # the cases that measure it
    if not (d["status"] == "ok").any() or d.loc[d["status"] == "ok", "_v"].isna().all():
        return None
    rows = series_columns(d, swept, exclude=("seed", x)) or ["case"]
    table = {}
    for key, g in d.groupby(rows, dropna=False, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        table[key] = {f"{x.rsplit('.', 1)[-1]} = {v:g}": _cell(c["_v"], c["status"])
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


def _summary(df: pd.DataFrame, manifest: dict) -> list[str]:
    counts = df["status"].value_counts().to_dict() if not df.empty else {}
    wall = numeric(df, "wall_time_s").sum() + numeric(df, "compile_time_s").sum()
    lines = [f"# Study `{manifest['name']}`", ""]
    if manifest.get("description"):
        lines += [manifest["description"].strip(), ""]
    lines += [
        f"- made by: `{manifest.get('command') or 'sphlab study ' + str(manifest.get('study_file'))}`",
        "- rebuilt by: `sphlab report DIR` from DIR/results.csv's sources (study.json, runs/)",
        f"- sphlab {manifest.get('sphlab_version', '?')}; {len(df)} points, "
        f"{df['run_id'].nunique() if not df.empty else 0} distinct runs; status: "
        + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())),
        f"- run time, summed over runs: {wall:.1f} s (compile included)",
        "",
    ]
    return lines


def _viscosity_section(df, swept, study: Study) -> list[str]:
    opts = study.figures.nu_eff_vs_f
    x = opts.x if opts else "kernel.f"
    missing = opts.missing_x if opts else 0.0
    out = []
    for metric, title in (("nu_eff_ratio", "erfc fit, wall offset fitted"),
                          ("nu_eff_ratio_fixed_offset", "erfc fit, wall at y = 0"),
                          ("nu_delta_ratio", "from delta(0.01 U) at the last sample")):
        table = pivot_against(df, swept, metric, x, missing)
        if table is not None:
            out += [f"### {metric}: {title}", "", to_markdown(table)]
    if out:
        out = [f"## Effective viscosity nu_eff / nu against {x}", "",
               f"Per kernel, wall model and orientation (rows) and {x} (columns; a circular "
               f"kernel counts as {missing:g}); mean ± std over seeds where repeated.", ""] + out
    return out


def _inviscid_section(df, swept) -> list[str]:
    if "nu_num" not in df.columns or numeric(df, "nu_num").isna().all():
        return []
    d = df[numeric(df, "nu_num").notna() | df["status"].ne("ok")]
    d = d[d.get("viscosity.name", pd.Series("none", index=d.index)) == "none"]
    if d.empty:
        return []
    cols = ["case"] + series_columns(d, swept)
    cols = list(dict.fromkeys(cols))
    show = [c for c in cols + ["status", "nu_num", "velocity_retention", "nu_num_rms"]
            if c in d.columns]
    return ["## Numerical viscosity of the inviscid cases", "",
            "nu_num: the viscosity whose 1-D diffusion of the initial profile best matches the "
            "measured profiles (0 is perfect).", "", to_markdown(d[show]), ""]


def _runs_section(df, swept, study: Study) -> list[str]:
    out = ["## Runs by case", ""]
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
    return ["## Unstable, failed and missing runs", "",
            to_markdown(bad[["run_id", "case", "status", "reason"]]), ""]


def _speed_section(df, swept, study: Study) -> list[str]:
    opts = study.figures.speed_accuracy
    if opts is None or opts.metric not in df.columns or opts.cost not in df.columns:
        return []
    ok = df[df["status"] == "ok"].copy()
    ok["error"] = (numeric(ok, opts.metric) - opts.target).abs()
    ok["cost"] = numeric(ok, opts.cost)
    ok = ok[np.isfinite(ok["error"]) & np.isfinite(ok["cost"]) & (ok["cost"] > 0)]
    if ok.empty:
        return []
    front = ok.iloc[figs.pareto_front(ok["cost"].to_numpy(), ok["error"].to_numpy())]
    keys = series_columns(ok, swept)
    show = list(dict.fromkeys(["run_id"] + keys + ["cost", "error", "particle_steps_per_s"]))
    return ["## Pareto front: cost against accuracy", "",
            f"cost = {opts.cost}, error = |{opts.metric} - {opts.target:g}|; no run is both "
            "cheaper and more accurate than these.", "", to_markdown(front[show]), ""]


def write_report(store, manifest: dict, df: pd.DataFrame) -> Path:
    """report.md and figures/ in the study directory; returns the report's path."""
    study = Study.model_validate(manifest["spec"])
    swept = manifest["swept"]
    fig_dir = store.root / "figures"
    drawn, problems = figs.draw_all(store, df, swept, study.figures, fig_dir)
    lines = _summary(df, manifest)
    if not df.empty:
        lines += _viscosity_section(df, swept, study)
        lines += _inviscid_section(df, swept)
        lines += _stability_section(df, study)
        lines += _speed_section(df, swept, study)
        lines += _runs_section(df, swept, study)
        lines += _problems_section(df)
    if drawn:
        lines += ["## Figures", ""]
        for name, caption in drawn:
            lines += [f"![{name}](figures/{name})", "", f"*{caption}*", ""]
    if problems:
        lines += ["## Figures not drawn", ""] + [f"- {p}" for p in problems] + [""]
    path = store.root / "report.md"
    atomic_write(path, "\n".join(lines).rstrip() + "\n")
    return path
