"""Sweep expansion: a study file becomes a list of validated run configs.

Each case (or the study itself, when it has none) is expanded as the product of its axes: every
``grid`` key is one axis, every ``zip`` group is one axis whose k-th point sets the k-th value of
each of its keys, and the seeds are the innermost axis. The study's own ``set``, ``grid``, ``zip``
and ``seeds`` apply to every case; a case's entries add to them (and win on the same key).
Every run config is validated before anything runs, so a bad sweep value fails fast.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..config import apply_overrides, load_yaml, to_dict, validate
from ..errors import UserError
from .spec import Case, Study, resolve_base
from .store import run_id


@dataclass
class Point:
    """One point of the sweep, before its config is resolved."""

    case: str
    values: dict[str, Any]  # swept dotted key -> value (seed included when repeated)
    base: str | dict  # a path or the mapping itself
    overrides: list[str]  # dotted KEY=VALUE, in the order they apply
    lines: dict = field(default_factory=dict)  # config key path -> line of the study file

    def label(self) -> str:
        vals = ", ".join(f"{k}={v}" for k, v in self.values.items())
        return f"case {self.case}" + (f": {vals}" if vals else "")


@dataclass
class Run:
    point: Point
    cfg: Any  # the validated RunConfig
    config: dict  # to_dict(cfg): what is hashed and written
    id: str


def yaml_value(value: Any) -> str:
    """A value as YAML text that config.parse_override reads back exactly (1e-05 stays a float)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=float("inf"), sort_keys=False)
    return text.removesuffix("\n...\n").strip()


def override(key: str, value: Any) -> str:
    return f"{key}={yaml_value(value)}"


def merged(study: Study, case: Case | None) -> dict:
    """The case's sweep with the study's entries underneath it."""
    case = case or Case(name=study.name)
    return {
        "base": case.base if case.base is not None else study.base,
        "set": {**study.set, **case.set},
        "grid": {**{k: v for k, v in study.grid.items() if k not in case.grid}, **case.grid},
        "zip": list(study.zip) + list(case.zip),
        "seeds": case.seeds if case.seeds is not None else study.study_seeds(),
    }


def _axes(m: dict) -> list[list[dict]]:
    axes = [[{key: v} for v in values] for key, values in m["grid"].items()]
    for group in m["zip"]:
        n = len(next(iter(group.values())))
        axes.append([{k: vals[i] for k, vals in group.items()} for i in range(n)])
    if m["seeds"] is not None:
        axes.append([{"seed": s} for s in m["seeds"]])
    return axes


def _study_lines(lines: dict, prefix: tuple, m_case: dict) -> dict:
    """Config key path -> study line for the keys this level sets or sweeps."""
    out = {}
    for section in ("set", "grid"):
        for key in m_case.get(section, {}):
            line = lines.get(prefix + (section, key))
            if line:
                out[tuple(key.split("."))] = line
    for j, group in enumerate(m_case.get("zip", [])):
        for key in group:
            line = lines.get(prefix + ("zip", str(j), key)) or lines.get(prefix + ("zip", key))
            if line:
                out[tuple(key.split("."))] = line
    return out


def expand(study: Study, lines: dict | None = None, cli_set: list[str] = ()) -> list[Point]:
    """The sweep's points, in a fixed order: cases in file order, axes as written, seeds last."""
    lines = lines or {}
    points = []
    cases = list(enumerate(study.cases)) or [(None, None)]
    top = _study_lines(lines, (), study.model_dump())
    for index, case in cases:
        m = merged(study, case)
        where = dict(top)
        if case is not None:
            where.update(_study_lines(lines, ("cases", str(index)), case.model_dump()))
        for combo in itertools.product(*_axes(m)):
            values = {k: v for d in combo for k, v in d.items()}
            overrides = [override(k, v) for k, v in m["set"].items()]
            overrides += [override(k, v) for k, v in values.items()]
            overrides += list(cli_set)
            cli_keys = {tuple(s.partition("=")[0].strip().split(".")) for s in cli_set}
            pt_lines = {k: n for k, n in where.items() if k not in cli_keys}
            points.append(Point(case.name if case else study.name, values, m["base"], overrides,
                                pt_lines))
    return points


def _base_data(base, study_path, cache: dict) -> tuple[dict, str]:
    if isinstance(base, dict):
        return base, "inline base"
    path = resolve_base(base, study_path)
    if path not in cache:
        cache[path] = load_yaml(path)[0]
    return cache[path], str(base)


def resolve(points: list[Point], study_path=None) -> list[Run]:
    """Validate every point's config (and its plugins' compatibility) or raise one UserError.

    Each problem is reported once, with the first run it occurs in and how many share it.
    """
    from ..run import assemble

    cache: dict = {}
    runs, problems = [], {}
    source = str(study_path) if study_path else "<study>"
    for pt in points:
        data, base_name = _base_data(pt.base, study_path, cache)
        try:
            cfg = validate(apply_overrides(data, pt.overrides), source, pt.lines)
            assemble(cfg)  # incompatible plugin choices fail here, not inside a worker
        except UserError as exc:
            for line in exc.problems:
                problems.setdefault(line, []).append(f"{pt.label()}; base {base_name}")
            continue
        config = to_dict(cfg)
        runs.append(Run(pt, cfg, config, run_id(config)))
    if problems:
        out = []
        for line, where in problems.items():
            more = f"; and {len(where) - 1} more run(s)" if len(where) > 1 else ""
            out.append(f"{line} [{where[0]}{more}]")
        raise UserError(out)
    return runs


def swept_keys(points: list[Point]) -> list[str]:
    """Every key a point sets, in order; a whole section swept (``orientation: [{...}]``) also
    names the leaves its values set (``orientation.follow``), which tell its runs apart."""
    keys: list[str] = []
    for pt in points:
        for k, v in pt.values.items():
            leaves = [f"{k}.{leaf}" for leaf in v] if isinstance(v, dict) else []
            keys += [key for key in (k, *leaves) if key not in keys]
    return keys


# The most points a study may have unless the user raises the cap (--max-runs): each is
# validated before anything runs (a few ms each) and listed in study.json.
MAX_RUNS = 5000


def count_points(study: Study) -> int:
    """The number of points expand() would make, without making them."""
    cases = study.cases or [None]
    return sum(math.prod(len(axis) for axis in _axes(merged(study, case))) for case in cases)


def check_count(study: Study, source: str, max_runs: int | None = None) -> int:
    n, cap = count_points(study), MAX_RUNS if max_runs is None else max_runs
    if n > cap:
        raise UserError(f"{source}: the study has {n} runs (cases x axes x seeds), more than "
                        f"{cap}; pass --max-runs {n} to run it anyway")
    return n


def load(study_path: str | Path, cli_set: list[str] = (),
         max_runs: int | None = None) -> tuple[Study, list[Run]]:
    from .spec import load_study

    study, lines = load_study(study_path)
    check_count(study, str(study_path), max_runs)
    runs = resolve(expand(study, lines, cli_set), study_path)
    check_panel_scenes(study, runs, str(study_path), lines)
    return study, runs


def check_panel_scenes(study: Study, runs: list[Run], source: str, lines: dict) -> None:
    """A per-flow metric names scenes; one that no run of the chart's cases is in (a typo)
    would drop its panel without a word, so it is refused here, with the study's scenes."""
    for k, opts in enumerate(study.figures.speed_accuracy or []):
        if not isinstance(opts.metric, dict):
            continue
        drawn = {r.config["scene"]["name"] for r in runs
                 if opts.cases is None or r.point.case in opts.cases}
        unknown = sorted(set(opts.metric) - drawn)
        if unknown:
            keys = [("figures", "speed_accuracy", str(k), "metric"),
                    ("figures", "speed_accuracy", "metric")]
            line = next((lines[key] for key in keys if key in lines), None)
            where = f"{source}:{line}" if line is not None else source
            raise UserError(f"{where}: figures.speed_accuracy.metric: no run of the chart is in "
                            f"scene {', '.join(map(repr, unknown))}; its scenes: "
                            f"{', '.join(sorted(drawn)) or '(none)'}")
