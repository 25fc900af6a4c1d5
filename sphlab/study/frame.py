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


def label(row, cols: list[str]) -> str:
    return ", ".join(f"{short(c)} {fmt(row[c])}" for c in cols) if cols else str(row.get("case", ""))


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
