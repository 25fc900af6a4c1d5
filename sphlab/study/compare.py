"""``sphlab report --compare A B``: what a change moved, metric by metric per case.

Two studies (their directories or their results.csv files) are matched run by run on what a
run *is* (its case, seed and swept config keys), never on its run id, which hashes the
version and the source and so differs whenever anything changed. Per case and metric the
table gives both means over the matched runs, the change and the largest change of one run;
a run that changed status is listed by itself, and runs found on one side only are counted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import UserError
from ..files import atomic_write

# Columns that say how a run went or where, not what it measured.
BOOKKEEPING = {"run_id", "status", "reason", "warnings", "command", "platform", "python_version",
               "numba_version", "sphlab_version", "compilations", "compile_time_s",
               "setup_time_s", "relax_time_s", "wall_time_s"}
# Numbers a run is set up with rather than measures (columns without a dot are metrics).
SETUP = {"case", "seed", "dt", "t_end", "n_steps", "n_particles", "n_wall_particles", "nu"}


def load_results(where: str | Path) -> pd.DataFrame:
    """A study's results.csv, given the study directory or the file."""
    path = Path(where)
    csv = path / "results.csv" if path.is_dir() else path
    if not csv.is_file():
        raise UserError(f"{where}: no results.csv (a study directory or its results.csv)")
    try:
        df = pd.read_csv(csv)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise UserError(f"{csv}: not a results table ({type(exc).__name__})") from None
    if "case" not in df.columns:
        raise UserError(f"{csv}: not a study's results table (no case column)")
    return df


def identity_columns(a: pd.DataFrame, b: pd.DataFrame) -> list[str]:
    """The columns that name a run in both tables: case, seed and the swept config keys."""
    keys = ["case"] + (["seed"] if "seed" in a and "seed" in b else [])
    return keys + sorted(c for c in a.columns if "." in c and c in b.columns)


def metric_columns(a: pd.DataFrame, b: pd.DataFrame, only: list[str] | None) -> list[str]:
    if only:
        missing = [m for m in only if m not in a.columns or m not in b.columns]
        if missing:
            raise UserError(f"--metrics: not in both tables: {', '.join(missing)}")
        return list(only)
    skip = BOOKKEEPING | SETUP
    return [c for c in a.columns if c in b.columns and c not in skip and "." not in c
            and pd.api.types.is_numeric_dtype(a[c]) and pd.api.types.is_numeric_dtype(b[c])]


def _keyed(df: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """One row per run identity (a repeated identity keeps its first run), keyed by strings."""
    out = df.copy()
    # each value as text, a missing one as "" (pandas' astype(str) keeps NaN as NaN since 3.0)
    out["_key"] = [" | ".join("" if pd.isna(v) else str(v) for v in row)
                   for row in out[keys].itertuples(index=False)]
    return out.drop_duplicates("_key").set_index("_key")


def compare(a: pd.DataFrame, b: pd.DataFrame, metrics: list[str] | None = None,
            rtol: float = 1e-9) -> dict:
    """{'moved': long table (case, metric, runs, a, b, change, max_change, relative),
    'unchanged': {case: n metrics}, 'setup': {case: [(column, a, b)]} where the runs were set up
    differently (dt, t_end, particles, nu), 'status': runs whose status changed,
    'only_a' / 'only_b': runs per case found on one side only}."""
    keys = identity_columns(a, b)
    ka, kb = _keyed(a, keys), _keyed(b, keys)
    both = ka.index.intersection(kb.index)
    cols = metric_columns(a, b, metrics)
    rows, unchanged = [], {}
    for case in dict.fromkeys(ka.loc[both, "case"]):
        idx = both[ka.loc[both, "case"].to_numpy() == case]
        unchanged[case] = 0
        for m in cols:
            va = pd.to_numeric(ka.loc[idx, m], errors="coerce").to_numpy(float)
            vb = pd.to_numeric(kb.loc[idx, m], errors="coerce").to_numpy(float)
            seen = np.isfinite(va) | np.isfinite(vb)
            if not seen.any():
                continue
            d = vb - va
            scale = np.maximum(np.abs(va), np.abs(vb))
            same = (np.isnan(va) == np.isnan(vb)) & ~(np.abs(d) > rtol * scale)
            if same[seen].all():
                unchanged[case] += 1
                continue
            fin = np.isfinite(d)
            ma, mb = np.nanmean(va) if np.isfinite(va).any() else np.nan, \
                np.nanmean(vb) if np.isfinite(vb).any() else np.nan
            rows.append({"case": case, "metric": m, "runs": int(seen.sum()), "a": ma, "b": mb,
                         "change": mb - ma,
                         "max_change": d[fin][np.argmax(np.abs(d[fin]))] if fin.any() else np.nan,
                         "relative": (mb - ma) / abs(ma) if ma else np.nan})
    setup = {}
    for case in unchanged:  # what the runs were set up with, where it differs: not like for like
        idx = both[ka.loc[both, "case"].to_numpy() == case]
        diff = []
        for c in sorted(SETUP - {"case", "seed"}):
            if c in ka.columns and c in kb.columns:
                va = pd.to_numeric(ka.loc[idx, c], errors="coerce").mean()
                vb = pd.to_numeric(kb.loc[idx, c], errors="coerce").mean()
                if not (np.isclose(va, vb, rtol=1e-12) or (np.isnan(va) and np.isnan(vb))):
                    diff.append((c, va, vb))
        if diff:
            setup[case] = diff
    sa, sb = ka.loc[both, "status"], kb.loc[both, "status"]
    moved_status = pd.DataFrame({"case": ka.loc[both, "case"], "a": sa, "b": sb,
                                 "reason_b": kb.loc[both].get("reason")})[sa != sb]
    return {"moved": pd.DataFrame(rows, columns=["case", "metric", "runs", "a", "b", "change",
                                                 "max_change", "relative"]),
            "unchanged": unchanged, "status": moved_status, "keys": keys, "setup": setup,
            "only_a": ka.loc[ka.index.difference(kb.index), "case"].value_counts().to_dict(),
            "only_b": kb.loc[kb.index.difference(ka.index), "case"].value_counts().to_dict()}


def _num(v) -> str:
    return "" if v is None or (isinstance(v, float) and np.isnan(v)) else f"{v:.5g}"


def markdown(res: dict, name_a: str, name_b: str) -> str:
    """The comparison as a page: per case, the metrics that moved; then status changes."""
    out = [f"# {name_b} against {name_a}", "",
           f"Runs matched on {', '.join(res['keys'])}; a change is B - A; the means are over "
           f"the matched runs of the case; max change: the largest of one run.", ""]
    moved = res["moved"]
    for case, n_same in res["unchanged"].items():
        sub = moved[moved["case"] == case]
        out.append(f"## {case}")
        out.append("")
        if case in res.get("setup", {}):
            changed = ", ".join(f"{c} {_num(a)} -> {_num(b)}" for c, a, b in res["setup"][case])
            out += [f"Set up differently (not like for like): {changed}.", ""]
        if sub.empty:
            out += [f"No metric moved ({n_same} compared).", ""]
            continue
        out += ["| metric | runs | A | B | change | max change | relative |",
                "| --- | --- | --- | --- | --- | --- | --- |"]
        for _, r in sub.iterrows():
            rel = "" if np.isnan(r["relative"]) else f"{100 * r['relative']:+.2f} %"
            out.append(f"| {r['metric']} | {r['runs']} | {_num(r['a'])} | {_num(r['b'])} | "
                       f"{_num(r['change'])} | {_num(r['max_change'])} | {rel} |")
        out += ["", f"{n_same} other metrics unchanged.", ""]
    if not res["status"].empty:
        out += ["## Runs whose status changed", "", "| case | A | B | reason in B |",
                "| --- | --- | --- | --- |"]
        out += [f"| {r['case']} | {r['a']} | {r['b']} | {r['reason_b'] if isinstance(r['reason_b'], str) else ''} |"
                for _, r in res["status"].iterrows()]
        out.append("")
    for side, name in (("only_a", name_a), ("only_b", name_b)):
        if res[side]:
            listed = ", ".join(f"{c} ({n})" for c, n in res[side].items())
            out += [f"Runs only in {name}: {listed}.", ""]
    return "\n".join(out)


def compare_main(a: str, b: str, metrics: list[str] | None, rtol: float,
                 csv: str | None) -> str:
    res = compare(load_results(a), load_results(b), metrics, rtol)
    if csv:
        atomic_write(Path(csv), res["moved"].to_csv(index=False))
    return markdown(res, str(a), str(b))
