"""The study file: a validated model of a sweep over run configs.

A study names a base run config (a path, or a mapping inline), dotted overrides that apply to
every run (``set``), sweep axes (``grid``: the full product; ``zip``: groups of axes that move
together), named ``cases`` that each add their own base, overrides and axes, repeats over
``seeds``, the ``metrics`` to tabulate, the ``figures`` to draw and the ``executor``.
Like run configs, a study is checked once, here: unknown keys are errors, and every error names
the file, the line and the key.
"""

from __future__ import annotations

import difflib
import fnmatch
import re
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..config import load_yaml
from ..errors import UserError
from .cluster import ClusterSpec

_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")

# The metrics report.md tabulates when a study does not choose (those a run lacks are skipped).
DEFAULT_METRICS = ["nu_eff_ratio", "nu_delta_ratio", "nu_num", "velocity_retention",
                   "psi6_final", "density_error_final"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _check_keys(axes: dict) -> dict:
    for key in axes:
        if not _KEY.match(key):
            raise ValueError(f"{key!r} is not a dotted config key (e.g. kernel.f)")
    return axes


def _check_name(v: str) -> str:
    if not _NAME.match(v):
        raise ValueError(f"{v!r}: a name is letters, digits, '_', '-' and '.'")
    return v


def _check_axes(axes: dict) -> dict:
    _check_keys(axes)
    for key, values in axes.items():
        if not values:
            raise ValueError(f"axis {key!r} has no values")
    return axes


class Sweep(_Strict):
    """What a study and each of its cases share: a base, overrides and sweep axes."""

    # A run config: a path (relative to the study file, the folder above it, or the working
    # directory) or the config mapping itself.
    base: str | dict[str, Any] | None = None
    # Dotted key -> value, applied to every run of this level (after the base, before the axes).
    set: dict[str, Any] = Field(default_factory=dict)
    # Dotted key -> list of values: every combination is a run (the full product).
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    # Groups of axes that move together: the k-th run of a group takes the k-th value of each.
    zip: list[dict[str, list[Any]]] = Field(default_factory=list)
    # Repeats: one run per seed (the config key ``seed``); none keeps the config's own seed.
    seeds: list[int] | None = None

    @field_validator("zip", mode="before")
    @classmethod
    def _one_group(cls, v):
        return [v] if isinstance(v, dict) else v  # a single group may be written as a mapping

    @field_validator("set")
    @classmethod
    def _set_keys(cls, v):
        return _check_keys(v)

    @field_validator("grid")
    @classmethod
    def _grid_axes(cls, v):
        return _check_axes(v)

    @field_validator("zip")
    @classmethod
    def _zip_axes(cls, v):
        for group in v:
            _check_axes(group)
            lengths = {k: len(vals) for k, vals in group.items()}
            if len(set(lengths.values())) > 1:
                raise ValueError(f"zipped axes must have equal lengths, got {lengths}")
        return v

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v):
        if v is not None and (not v or len(set(v)) != len(v) or min(v) < 0):
            raise ValueError("seeds must be a non-empty list of distinct integers >= 0")
        return v

    @model_validator(mode="after")
    def _axes_once(self):
        keys = list(self.grid) + [k for group in self.zip for k in group]
        repeated = sorted({k for k in keys if keys.count(k) > 1})
        if repeated:
            raise ValueError(f"swept twice: {', '.join(repeated)}")
        if "seed" in keys and self.seeds is not None:
            raise ValueError("seed is swept and 'seeds' is given: use one of them")
        return self


class Case(Sweep):
    # The case's name: the ``case`` column of results.csv.
    name: str

    @field_validator("name")
    @classmethod
    def _name(cls, v):
        return _check_name(v)


class _CaseFilter(_Strict):
    # Only these study cases (null: all); a study that sweeps unrelated axes in its cases draws
    # each chart from the cases it is about, not one legend entry per combination.
    cases: list[str] | None = None


class NuEffFigure(_CaseFilter):
    # The swept parameter on the x axis; runs without it (a circular kernel has no f) sit at 0.
    x: str = "kernel.f"
    missing_x: float = 0.0
    metric: str = "nu_eff_ratio"


class SpeedAccuracyFigure(_CaseFilter):
    # Cost: any column of results.csv (loop_time_s: the time loop without compilation, the
    # cost of a method; wall_time_s includes compiling on a cold cache); error: |metric - target|.
    # ``metric``: one column for every flow, or scene name -> column (each flow's panel from
    # the estimator that reads all of its runs; a flow not named is left out). ``target``: the
    # exact value, or a column holding each run's own zero (operator_moment: the error is then
    # the scheme's numerical viscosity apart from its viscous operator's).
    cost: str = "loop_time_s"
    metric: str | dict[str, str] = "nu_eff_ratio"
    target: float | str = 1.0

    @field_validator("target")
    @classmethod
    def _target(cls, v):
        if isinstance(v, str):
            if not v.strip():
                raise ValueError("give a number or a column name")
            try:  # YAML reads 1e-3 as a string
                return float(v)
            except ValueError:
                return v
        return v

    def target_name(self) -> str:
        return self.target if isinstance(self.target, str) else f"{self.target:g}"

    def metric_of(self, scene) -> str | None:
        """The metric of a flow's panel (None: the flow is not drawn)."""
        return self.metric.get(scene) if isinstance(self.metric, dict) else self.metric

    def metrics(self) -> list[str]:
        return sorted(set(self.metric.values())) if isinstance(self.metric, dict) else [self.metric]


class StabilityMapFigure(_Strict):
    # The two swept parameters the map is drawn over (the paper's instability sits in f).
    x: str = "kernel.f"
    y: str = "scheme.dt"
    missing: float = 0.0


class ConvergenceFigure(_CaseFilter):
    # nu_eff / nu against a resolution (scheme.dt at fixed dx, scene.dx with h / dx and the dt
    # rule fixed), one panel per scene, one line per scheme, log axes. ``cases``: names or
    # shell patterns (rayleigh_*_dt); null: every case that sweeps x.
    x: str = "scheme.dt"
    metric: str = "nu_eff_ratio"
    # The reference slope drawn: |metric - 1| ~ x^order.
    order: float = Field(1.0, gt=0)


class ProfilesFigure(_Strict):
    # The most panels (series) a profile figure draws; extra series are left out, and said so.
    max_series: int = Field(6, ge=1, le=24)
    # Profiles drawn per panel over a run's samples (evenly spaced in time).
    times: int = Field(6, ge=2, le=50)


class Figures(_Strict):
    """Which figures to draw; a figure left out is not drawn. Each takes its options."""

    nu_eff_vs_f: NuEffFigure | None = None
    # One chart or several (speed_accuracy.png, speed_accuracy_2.png, ...).
    speed_accuracy: list[SpeedAccuracyFigure] | None = None
    # One map or several (stability_map.png, stability_map_2.png, ...).
    stability_map: list[StabilityMapFigure] | None = None
    profiles: ProfilesFigure | None = None
    # One chart or several (convergence_<x>_<metric>.png each).
    convergence: list[ConvergenceFigure] | None = None

    @model_validator(mode="before")
    @classmethod
    def _names(cls, v):
        if isinstance(v, list):  # [nu_eff_vs_f, profiles]: each with its default options
            if not all(isinstance(n, str) for n in v):
                raise ValueError("a list of figures holds names; give options as a mapping")
            v = {n: {} for n in v}
        if isinstance(v, dict):
            v = {k: ({} if opts is None else opts) for k, opts in v.items()}
            for many in ("speed_accuracy", "stability_map", "convergence"):
                if isinstance(v.get(many), dict):
                    v[many] = [v[many]]
        return v


ALL_FIGURES = {"nu_eff_vs_f": {}, "speed_accuracy": {}, "stability_map": {}, "profiles": {}}


class ExecutorSpec(_Strict):
    # local: a process pool on this machine; dask: a dask.distributed scheduler.
    name: Literal["local", "dask"] = "local"
    # Parallel runs; null: the number of cores (local) or the cluster's workers (dask).
    workers: int | None = Field(None, ge=1)
    # The dask scheduler's address (tcp://host:8786); null starts a LocalCluster on loopback.
    scheduler: str | None = None
    # A cluster for dask to start (see sphlab.study.cluster and docs/cluster.md); null: none.
    cluster: ClusterSpec | None = None


class Study(Sweep):
    # The study's name: the default results directory is results/<name>.
    name: str
    description: str = ""
    cases: list[Case] = Field(default_factory=list)
    # Seeds 0 .. repeats-1: a shorthand for ``seeds``.
    repeats: int | None = Field(None, ge=1)
    metrics: list[str] = Field(default_factory=lambda: list(DEFAULT_METRICS))
    figures: Figures = Field(default_factory=lambda: Figures.model_validate(ALL_FIGURES))
    executor: ExecutorSpec = ExecutorSpec()

    @field_validator("name")
    @classmethod
    def _name(cls, v):
        return _check_name(v)

    @model_validator(mode="after")
    def _study(self):
        if self.repeats is not None and self.seeds is not None:
            raise ValueError("give 'seeds' or 'repeats', not both")
        names = [c.name for c in self.cases]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"case names must be unique: {', '.join(repeated)}")
        if self.base is None and (not self.cases or any(c.base is None for c in self.cases)):
            raise ValueError("no base config: give 'base' for the study or for every case")
        charts = [("nu_eff_vs_f", self.figures.nu_eff_vs_f)]
        charts += [("speed_accuracy", o) for o in self.figures.speed_accuracy or []]
        for fig, opts in charts:
            unknown = sorted(set(opts.cases or []) - set(names)) if opts is not None else []
            if unknown:
                raise ValueError(f"figures.{fig}.cases: no such case: {', '.join(unknown)}")
        for opts in self.figures.convergence or []:
            unknown = [c for c in opts.cases or [] if not fnmatch.filter(names, c)]
            if unknown:
                raise ValueError(f"figures.convergence.cases: no case matches: "
                                 f"{', '.join(unknown)}")
        return self

    def study_seeds(self) -> list[int] | None:
        if self.repeats is not None:
            return list(range(self.repeats))
        return self.seeds


_ALL_KEYS = sorted({k for m in (Study, Case, Figures, NuEffFigure, SpeedAccuracyFigure,
                                 StabilityMapFigure, ProfilesFigure, ConvergenceFigure,
                                 ExecutorSpec)
                     for k in m.model_fields})


def _format(err: dict, source: str, lines: dict) -> str:
    loc = tuple(str(p) for p in err["loc"])
    key = ".".join(loc) or "(top level)"
    line = None
    for n in range(len(loc), 0, -1):  # the deepest key on the file's line map
        line = lines.get(tuple(loc[:n]))
        if line:
            break
    where = f"{source}:{line}" if line else source
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        near = difflib.get_close_matches(loc[-1], _ALL_KEYS, n=1)
        return f"{where}: {key}: unknown key" + (f"; did you mean {near[0]!r}?" if near else "")
    if err["type"] == "missing":
        return f"{where}: {key}: required, but missing"
    return f"{where}: {key}: {msg}"


def _list_lines(node, prefix=()) -> dict:
    """Line map with list items addressed by index (cases.0.name), which config._line_map lacks."""
    import yaml

    lines = {}
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            path = prefix + (str(k.value),)
            lines[path] = k.start_mark.line + 1
            lines.update(_list_lines(v, path))
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            path = prefix + (str(i),)
            lines[path] = v.start_mark.line + 1
            lines.update(_list_lines(v, path))
    return lines


def parse_study(data: dict, source: str = "<study>", lines: dict | None = None) -> Study:
    try:
        return Study.model_validate(data)
    except ValidationError as exc:
        problems = [_format(e, source, lines or {}) for e in exc.errors()]
        raise UserError(list(dict.fromkeys(problems))) from None


def load_study(path: str | Path) -> tuple[Study, dict]:
    """(the validated study, its line map: key path -> line, list items by index)."""
    data, _, node = load_yaml(path, with_node=True)  # syntax, bounds, duplicates: config's messages
    lines = _list_lines(node)
    return parse_study(data, str(path), lines), lines


def resolve_base(base: str, study_path: str | Path | None) -> Path:
    """A base config path: relative to the study file, the folder above it, or the cwd."""
    p = Path(base)
    if p.is_absolute():
        return p
    here = Path(study_path).resolve().parent if study_path else Path.cwd()
    for root in (here, here.parent, Path.cwd()):
        try:
            if (root / p).exists():
                return root / p
        except PermissionError:  # it is there but cannot be reached: load_yaml says so in a line
            return root / p
    return p  # load_yaml names it: "no such file"
