"""Run configs: YAML in, typed and validated models out, errors a user can act on.

The schema is derived from the registries: each family section is a union of the registered
plugins' parameter models, tagged by ``name``. A config is validated once, here; past this
edge the code trusts it.
"""

from __future__ import annotations

import copy
import difflib
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from .errors import UserError
from .monitor import MonitorParams
from .registry import FAMILIES, Registry, registries


class RunParams(BaseModel):
    """How long to run and what to record. Every default is here, and commented."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # End time in the scene's normalised units; null takes the scene's paper duration.
    t_end: float | None = Field(None, gt=0)
    # Time between diagnostic samples (profiles, timeseries); null takes the scene's cadence.
    sample_every: float | None = Field(None, gt=0)
    # Number of particle snapshots written over the run (0: none, 1: the last state only).
    snapshots: int = Field(3, ge=0)
    # Draw the run's figures into DIR/figures.
    figures: bool = True
    # Numba threads for the compiled loops (results are bitwise deterministic only with 1).
    threads: int = Field(1, ge=1)
    # The stability monitor's bounds: past any of them a run ends with status 'unstable'.
    monitor: MonitorParams = MonitorParams()


# The plugin a section takes when a config leaves it out.
SECTION_DEFAULTS: dict[str, str | None] = {
    "scene": None,  # required: a config must say what it simulates
    "scheme": "density_homogenization",
    "kernel": "m4",
    "wall_model": "normal_only",
    "viscosity": "none",
    "orientation": "fixed",
}


def _section_model(family: str, reg: Registry):
    """A pydantic union of the family's plugins, discriminated by their name."""
    members = []
    for name in reg.names():
        cls = reg.get(name)
        members.append(create_model(
            f"{family}:{name}", __base__=cls.Params, name=(Literal[name], ...)))
    if not members:
        return None
    if len(members) == 1:
        return members[0]
    return Annotated[Union[tuple(members)], Field(discriminator="name")]


@lru_cache(maxsize=None)
def config_model() -> type[BaseModel]:
    """The RunConfig model for the plugins installed now."""
    regs = registries()
    fields: dict[str, Any] = {}
    for family in FAMILIES:
        model = _section_model(family, regs[family])
        if model is None:
            continue
        default = SECTION_DEFAULTS.get(family)
        fields[family] = (model, ... if default is None else None)
    fields["run"] = (RunParams, RunParams())
    fields["seed"] = (int, Field(0, ge=0))
    return create_model("RunConfig", __config__=ConfigDict(extra="forbid", frozen=True), **fields)


# ---------------------------------------------------------------------------------------------
# Loading, overrides and defaults


def load_yaml(path: str | Path) -> tuple[dict, dict]:
    """Parse a YAML file into (data, line map). Syntax errors become UserErrors with the place."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        node = yaml.compose(text)
        data = yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f":{mark.line + 1}:{mark.column + 1}" if mark else ""
        raise UserError(f"{path}{where}: YAML syntax error: {exc.problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a mapping of sections at the top, found {type(data).__name__}")
    return data, _line_map(node)


def _line_map(node, prefix: tuple = ()) -> dict[tuple, int]:
    """Key path -> 1-based YAML line, for error messages."""
    lines: dict[tuple, int] = {}
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            path = prefix + (key.value,)
            lines[path] = key.start_mark.line + 1
            lines.update(_line_map(value, path))
    return lines


def parse_override(text: str) -> tuple[list[str], Any]:
    """``kernel.f=0.6`` -> (["kernel", "f"], 0.6); the value is read as YAML."""
    key, sep, raw = text.partition("=")
    if not sep or not key.strip():
        raise UserError(f"--set {text!r}: expected KEY=VALUE, e.g. --set kernel.f=0.6")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        value = raw
    return key.strip().split("."), value


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Set dotted keys in a copy of ``data``. Changing a plugin's name keeps no stale params."""
    data = copy.deepcopy(data)
    for text in overrides:
        keys, value = parse_override(text)
        node = data
        for k in keys[:-1]:
            if not isinstance(node.get(k), dict):
                node[k] = {}
            node = node[k]
        node[keys[-1]] = value
    return data


def with_defaults(data: dict) -> dict:
    """Fill omitted plugin sections with their default plugin."""
    data = dict(data)
    for family, default in SECTION_DEFAULTS.items():
        if default is not None and data.get(family) is None:
            data[family] = {"name": default}
    return data


# ---------------------------------------------------------------------------------------------
# Validation and error text


def _nearest(word: str, allowed: list[str]) -> list[str]:
    return difflib.get_close_matches(word, allowed, n=len(allowed), cutoff=0.0) or allowed


def _fields_at(loc: tuple) -> list[str] | None:
    """Field names of the model that sits at ``loc`` (a path without the unknown key)."""
    model = config_model()
    regs = registries()
    if not loc:
        return list(model.model_fields)
    if loc[0] == "run" and len(loc) == 1:
        return list(RunParams.model_fields)
    if loc[0] in regs and len(loc) == 2 and loc[1] in regs[loc[0]].entries:
        return ["name", *regs[loc[0]].get(loc[1]).Params.model_fields]
    return None


def _format_error(err: dict, data: dict, source: str, lines: dict) -> str:
    regs = registries()
    loc = tuple(err["loc"])
    # Discriminated unions put the plugin name into the location: drop it for the user.
    if len(loc) >= 2 and loc[0] in regs and loc[1] in regs[loc[0]].entries:
        path, model_loc = (loc[0],) + loc[2:], loc[:2]
    else:
        path, model_loc = loc, loc[:-1]
    key = ".".join(str(p) for p in path) or "(top level)"
    line = lines.get(tuple(str(p) for p in path))
    where = f"{source}:{line}" if line else source
    kind = err["type"]
    if kind == "union_tag_invalid" or kind == "literal_error" and path[-1] == "name":
        family = path[0]
        given = err.get("ctx", {}).get("tag", err.get("input"))
        near = regs[family].nearest(str(given))
        return f"{where}: {family}.name: unknown {family} {given!r}; registered: {', '.join(near)}"
    if kind == "union_tag_not_found":
        return (f"{where}: {key}: a {key} section needs a 'name'; registered: "
                f"{', '.join(regs[path[0]].names())}")
    if kind == "extra_forbidden":
        allowed = _fields_at(model_loc) or []
        near = _nearest(str(path[-1]), allowed)
        hint = f"; did you mean {near[0]!r}? allowed: {', '.join(sorted(allowed))}" if allowed else ""
        return f"{where}: {key}: unknown key{hint}"
    if kind == "missing":
        return f"{where}: {key}: required, but missing"
    value = err.get("input")
    return f"{where}: {key}: {err['msg']} (got {value!r})"


def validate(data: dict, source: str = "<config>", lines: dict | None = None):
    """Validate a config mapping into the RunConfig model, or raise one UserError for all problems."""
    data = with_defaults(data)
    for family in FAMILIES:  # a bare plugin name is shorthand for {name: ...}
        if isinstance(data.get(family), str):
            data[family] = {"name": data[family]}
    try:
        return config_model().model_validate(data)
    except ValidationError as exc:
        problems = [_format_error(e, data, source, lines or {}) for e in exc.errors()]
        raise UserError(list(dict.fromkeys(problems))) from None


def load_config(path: str | Path, overrides: list[str] = ()):
    data, lines = load_yaml(path)
    return validate(apply_overrides(data, list(overrides)), str(path), lines)


def to_dict(cfg) -> dict:
    """The resolved config as plain data (what config.yaml and the run hash are made of)."""
    return cfg.model_dump(mode="json")


def dump_yaml(cfg) -> str:
    return yaml.safe_dump(to_dict(cfg), sort_keys=False)
