"""Helpers over results.csv shared by the report and the figures: groups, labels, markdown."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

LABEL_NAMES = ["kernel.name", "wall_model.name", "orientation.name", "viscosity.name",
               "scheme.name", "scene.name"]
# worst last: a cell of a stability map shows the worst status of its runs
STATUS_ORDER = {"ok": 0, "decoupled": 1, "unstable": 2, "failed": 3, "missing": 4}


def varying(df: pd.DataFrame, candidates: list[str]) -> list[str]:
    """The candidate columns that take more than one value in df (NaN counts as a value)."""
    out = []
    for c in candidates:
        if c in df.columns and df[c].astype(str).nunique(dropna=False) > 1:
            out.append(c)
    return out


def series_columns(df: pd.DataFrame, swept: list[str], exclude: tuple = ("seed",)) -> list[str]:
    """What tells runs apart, apart from ``exclude``: case, plugin names and swept keys."""
    cands = ["case"] + LABEL_NAMES + [k for k in swept if k not in LABEL_NAMES]
    return [c for c in varying(df, cands) if c not in exclude and not _derived(c, exclude)]


def _derived(col: str, exclude: tuple) -> bool:
    # kernel.f comes from a swept whole section (kernel: {...}) as well as from kernel.f itself
    return any(col.startswith(e + ".") for e in exclude)


def short(col: str) -> str:
    return col.removesuffix(".name")


def fmt(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, (float, np.floating)):
        return f"{v:.4g}"
    return str(v)


# How a label names a column's value: by the value alone, or with a short key before it.
BARE = ("case", "kernel.name", "scheme.name", "scene.name")
KEY_NAMES = {"orientation.name": "axes", "wall_model.name": "walls", "viscosity.name": "viscosity"}
# Columns a label leaves out first when the others still tell the series apart.
DROP_FIRST = ["viscosity.name", "scene.name", "scheme.name", "wall_model.name"]


def _part(row, col: str) -> str:
    if col in BARE or not fmt(row[col]):
        return fmt(row[col])
    return f"{KEY_NAMES.get(col, col.rsplit('.', 1)[-1])} {fmt(row[col])}"


def label(row, cols: list[str]) -> str:
    """The series' name: its values of ``cols`` (a run without a key, M4's f, leaves it out)."""
    parts = [_part(row, c) for c in cols]
    # a case named after its kernel says it once ("m4", not "m4, m4")
    parts = [p for k, p in enumerate(parts) if p and p not in parts[:k]]
    return ", ".join(parts) if cols else str(row.get("case", ""))


def distinct_columns(rows: pd.DataFrame, cols: list[str]) -> list[str]:
    """The fewest of ``cols`` whose values still tell ``rows`` (one per series) apart: a label
    need not repeat what another column already says (a case that fixes the kernel, ...)."""
    def n_distinct(cs):
        return rows[cs].astype(str).drop_duplicates().shape[0] if cs else 1

    keep, target = list(cols), n_distinct(list(cols))
    # plugin names and the study's own case names say most: they go last
    rest = [c for c in keep if c not in DROP_FIRST and c != "case"]
    order = ([c for c in DROP_FIRST if c in keep] + [c for c in rest if not c.endswith(".name")]
             + [c for c in rest if c.endswith(".name")] + [c for c in keep if c == "case"])
    for c in order:
        trial = [k for k in keep if k != c]
        if trial and n_distinct(trial) == target:
            keep = trial
    # a series whose kept values are all missing (WCSPH has no N) would have no name at all
    if "case" in cols and "case" not in keep and \
            any(not label(row, keep) for _, row in rows.iterrows()):
        keep = ["case"] + keep
    return keep


# Axis labels a reader understands, with units (lengths in h, speeds in U, times in h / U).
READABLE = {
    "kernel.f": "flattening f (circular kernel: 0)",
    "kernel.h": "smoothing length h (spacings)",
    "scene.dx": "particle spacing dx (h)",
    "scene.length": "periodic length (h)",
    "scene.height": "channel height (h)",
    "scene.r_out": "outer radius of the annulus (h)",
    "scheme.dt": "time step dt (h / U)",
    "scene.frame_velocity": "velocity of the frame (U)",
    "scheme.iterations": "corrector iterations N",
    "scheme.bound_fraction": "C / linear stability bound",
    "scheme.correction": "corrector strength C",
    "viscosity.nu": "viscosity nu (U h)",
    "nu_eff_ratio": "nu_eff / nu (erfc fit, no-slip plane fitted)",
    "nu_eff_ratio_fixed_offset": "nu_eff / nu (erfc fit, plane at the wall surface)",
    "nu_flux_ratio": "nu_flux / nu (momentum flux)",
    "nu_delta_ratio": "nu_delta / nu (delta(0.01 U), the paper's)",
    "nu_excess": "nu_eff - nu (U h)",
    "nu_num": "numerical viscosity nu_num (U h)",
    "loop_time_s": "time loop (s, compilation excluded)",
    "wall_time_s": "whole run (s, compilation included)",
    "orientation.name": "orientation strategy",
    "kernel.name": "kernel",
    "scheme.name": "scheme",
    "viscosity.name": "viscosity operator",
    "wall_model.name": "wall model",
    "wall_model.no_slip": "no-slip velocity of the wall particles",
    "wall_model.wall_density": "density of the wall particles",
}


def readable(col: str, scenes=()) -> str:
    """A column's axis label; ``scenes``, the scene names drawn, say which estimator
    nu_eff_ratio is (the erfc fit of a wall flow, the decay of the Taylor-Green mode)."""
    if col == "nu_eff_ratio" and set(scenes) == {"taylor_green"}:
        return "nu_eff / nu (decay rate of the mode)"
    if col == "nu_eff_ratio" and "taylor_green" in set(scenes):
        return "nu_eff / nu (erfc fit; Taylor-Green: decay rate)"
    return READABLE.get(col, col)


def numeric(df: pd.DataFrame, col: str, missing: float | None = None) -> pd.Series:
    if col not in df.columns:
        return pd.Series(missing if missing is not None else np.nan, index=df.index, dtype=float)
    s = pd.to_numeric(df[col], errors="coerce")
    return s.fillna(missing) if missing is not None else s


def markdown_table(df: pd.DataFrame) -> str:
    """A GitHub markdown table; numbers to 4 significant digits, '|' escaped, index dropped."""
    if df.empty:
        return "(no rows)\n"
    cols = [str(c) for c in df.columns]
    cells = [[fmt(v).replace("|", "\\|").replace("\n", " ") for v in row]
             for row in df.itertuples(index=False)]
    numeric_col = [pd.api.types.is_numeric_dtype(df[c]) for c in df.columns]
    align = ["---:" if n else ":---" for n in numeric_col]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in cells]
    return "\n".join(lines) + "\n"


def to_markdown(df: pd.DataFrame) -> str:
    """DataFrame.to_markdown where tabulate is installed, the small renderer above otherwise."""
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return markdown_table(df)
    if df.empty:
        return "(no rows)\n"
    return df.to_markdown(index=False, floatfmt=".4g") + "\n"
