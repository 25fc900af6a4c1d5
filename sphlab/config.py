"""Run configs: YAML in, typed and validated models out, errors a user can act on.

The schema is derived from the registries: each family section is a union of the registered
plugins' parameter models, tagged by ``name``. A config is validated once, here; past this
edge the code trusts it.
"""

from __future__ import annotations

import copy
import difflib
import re
import reprlib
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
    # The most particles (fluid and wall) a run may have; null: as many as fit in memory.
    max_particles: int | None = Field(None, ge=1)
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


_MODEL: tuple = (None, None)  # (the registries a model was derived from, the model)


def config_model() -> type[BaseModel]:
    """The RunConfig model for the plugins installed now: derived again whenever the
    registries are (``registries(reload=True)``), so the schema never outlives them."""
    global _MODEL
    regs = registries()
    if _MODEL[0] is not regs:
        _MODEL = (regs, _derive_model(regs))
    return _MODEL[1]


def _derive_model(regs) -> type[BaseModel]:
    fields: dict[str, Any] = {}
    for family in FAMILIES:
        model = _section_model(family, regs[family])
        if model is None:
            continue
        # A section may be left out only when its default plugin is installed (see with_defaults).
        fields[family] = (model, None if _default_plugin(family) else ...)
    fields["run"] = (RunParams, RunParams())
    fields["seed"] = (int, Field(0, ge=0))
    return create_model("RunConfig", __config__=ConfigDict(extra="forbid", frozen=True), **fields)


# ---------------------------------------------------------------------------------------------
# Loading, overrides and defaults


# Bounds on what a YAML file may expand to. A config or study file is a few hundred values;
# aliases let a 1 kB file stand for billions of them (an "alias bomb"), which every walk over
# the data (line maps, validation, messages) would then take hours and gigabytes to visit.
MAX_NODES = 100_000  # values after aliases are expanded
MAX_DEPTH = 64  # nesting of mappings and lists (Python's recursion limit is ~1000 frames)
MAX_INT_DIGITS = 30  # no parameter needs more; int('9' * 5000) raises ValueError


_FLOAT_1_2 = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)[eE][-+]?[0-9]+$")


class TooLarge(yaml.MarkedYAMLError):
    """Valid YAML, but past one of the bounds above."""


class BoundedLoader(yaml.SafeLoader):
    """SafeLoader that refuses alias bombs, deep nesting, self-referring aliases and huge
    integers with a YAML error at the place, and reads ``1e-4`` as a float (YAML 1.2; YAML 1.1
    makes it a string, which strict validation would then refuse)."""

    def __init__(self, stream):
        super().__init__(stream)
        self._size: dict[int, int] = {}  # id(node) -> its size with aliases expanded
        self._depth = 0

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            target = self.anchors.get(event.anchor)
            if target is not None and id(target) not in self._size:
                raise TooLarge(
                    None, None, f"alias *{event.anchor} refers to a value that contains it",
                    event.start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise TooLarge(
                    None, None, f"nested deeper than {MAX_DEPTH} levels", event.start_mark)
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        self._size[id(node)] = size = self._node_size(node)
        if size > MAX_NODES:
            raise TooLarge(
                None, None, f"expands to more than {MAX_NODES} values (aliases repeat their "
                            f"value each time they are used)", node.start_mark)
        return node

    def _node_size(self, node) -> int:
        if isinstance(node, yaml.SequenceNode):
            return 1 + sum(self._size.get(id(v), 1) for v in node.value)
        if isinstance(node, yaml.MappingNode):
            return 1 + sum(self._size.get(id(k), 1) + self._size.get(id(v), 1)
                           for k, v in node.value)
        return 1

    def construct_yaml_int(self, node):
        digits = len(node.value.lstrip("+-").replace("_", ""))
        if digits > MAX_INT_DIGITS:
            raise TooLarge(
                None, None, f"an integer of {digits} digits is too large", node.start_mark)
        return super().construct_yaml_int(node)


BoundedLoader.add_constructor("tag:yaml.org,2002:int", BoundedLoader.construct_yaml_int)
BoundedLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+.0123456789"))


def parse_yaml(text: str):
    """(node, data) of one YAML document through BoundedLoader; raises yaml.YAMLError."""
    loader = BoundedLoader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
    finally:
        loader.dispose()
    return node, data


def _short(value: Any) -> str:
    """A value for an error message: never longer than a line, whatever the user gave."""
    text = _REPR.repr(value)
    return text if len(text) <= 100 else text[:97] + "..."


_REPR = reprlib.Repr()  # (keyword arguments only from Python 3.12)
_REPR.maxlevel, _REPR.maxstring, _REPR.maxlong, _REPR.maxother = 2, 60, 40, 60
_REPR.maxtuple = _REPR.maxlist = _REPR.maxdict = _REPR.maxset = 4


def load_yaml_node(path: str | Path) -> tuple[Any, Any]:
    """Parse a YAML file into (data, node). Every error is a UserError with the place."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:  # a binary file, or not UTF-8: not a traceback
        raise UserError(f"{path}: not a UTF-8 text file (byte {exc.start})") from None
    try:
        node, data = parse_yaml(text)
    except TooLarge as exc:
        mark = exc.problem_mark
        raise UserError(f"{path}:{mark.line + 1}:{mark.column + 1}: {exc.problem}") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f":{mark.line + 1}:{mark.column + 1}" if mark else ""
        raise UserError(f"{path}{where}: YAML syntax error: {exc.problem}") from None
    except yaml.reader.ReaderError as exc:  # a control character: not a MarkedYAMLError
        line = text.count("\n", 0, exc.position) + 1
        column = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        char = exc.character if isinstance(exc.character, str) else chr(exc.character)
        raise UserError(f"{path}:{line}:{column}: YAML error: character U+{ord(char):04X} "
                        f"is not allowed in YAML") from None
    except yaml.YAMLError as exc:  # any other: one line, never a traceback
        raise UserError(f"{path}: YAML error: {' '.join(str(exc).split())[:200]}") from None
    except (RecursionError, MemoryError) as exc:  # the bounds above should make these unreachable
        raise UserError(f"{path}: YAML error: too large or too deeply nested "
                        f"({type(exc).__name__})") from None
    return data, node


def load_yaml(path: str | Path, with_node: bool = False) -> tuple:
    """Parse a YAML file into (data, line map), and its node tree ``with_node``. Syntax errors
    become UserErrors with the place."""
    path = Path(path)
    data, node = load_yaml_node(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a mapping of sections at the top, found {type(data).__name__}")
    duplicates: list[str] = []
    lines = _line_map(node, duplicates=duplicates)
    if duplicates:  # YAML keeps the last silently, which would hide a whole section
        raise UserError([f"{path}:{d}" for d in duplicates])
    return (data, lines, node) if with_node else (data, lines)


def _line_map(node, prefix: tuple = (), duplicates: list | None = None) -> dict[tuple, int]:
    """Key path -> 1-based YAML line, for error messages; repeated keys go to ``duplicates``."""
    lines: dict[tuple, int] = {}
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            path = prefix + (key.value,)
            line = key.start_mark.line + 1
            if path in lines and duplicates is not None:
                duplicates.append(f"{line}: {'.'.join(map(str, path))}: duplicate key "
                                  f"(first at line {lines[path]})")
            lines[path] = line
            lines.update(_line_map(value, path, duplicates))
    return lines


def parse_override(text: str) -> tuple[list[str], Any]:
    """``kernel.f=0.6`` -> (["kernel", "f"], 0.6); the value is read as YAML."""
    key, sep, raw = text.partition("=")
    if not sep or not key.strip():
        raise UserError(f"--set {text!r}: expected KEY=VALUE, e.g. --set kernel.f=0.6")
    try:
        value = parse_yaml(raw)[1] if raw.strip() else None
    except yaml.YAMLError:
        value = raw
    return key.strip().split("."), value


def _default_plugin(family: str) -> str | None:
    """The plugin an omitted section takes, if it is installed."""
    default = SECTION_DEFAULTS.get(family)
    return default if default is not None and default in registries()[family].entries else None


def _plugin_section(data: dict, family: str) -> dict:
    """``data[family]`` as a mapping: a bare name is ``{name: ...}``, an omitted section is its
    default plugin, so that ``--set kernel.h=1.2`` keeps the plugin the file (or default) chose."""
    section = data.get(family)
    if isinstance(section, str):
        section = {"name": section}
    elif section is None:
        default = _default_plugin(family)
        section = {"name": default} if default else {}
    elif not isinstance(section, dict):
        section = {}
    data[family] = section
    return section


def _choose_plugin(data: dict, family: str, name: Any) -> None:
    """Switch a section to plugin ``name``, dropping the params the new plugin does not take."""
    section = _plugin_section(data, family)
    if section.get("name") == name:
        return
    entries = registries()[family].entries
    known = isinstance(name, str) and name in entries
    accepted = entries[name].cls.Params.model_fields if known else {}
    data[family] = {"name": name, **{k: v for k, v in section.items() if k in accepted}}


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Set dotted keys in a copy of ``data``. Changing a plugin's name keeps no stale params.

    Plugin choices (``kernel.name=x`` or ``kernel=x``) apply first, whatever their order on the
    command line, so that ``--set kernel.f=0.6 --set kernel.name=elliptic`` keeps the f.
    """
    data = copy.deepcopy(data)
    parsed = [parse_override(text) for text in overrides]

    def choice(keys, value):
        bare = len(keys) == 1 and isinstance(value, str)
        return keys[0] in FAMILIES and (keys[1:] == ["name"] or bare)

    for keys, value in [p for p in parsed if choice(*p)] + [p for p in parsed if not choice(*p)]:
        if choice(keys, value):
            _choose_plugin(data, keys[0], value)
            continue
        node = data
        for depth, k in enumerate(keys[:-1]):
            if depth == 0 and k in FAMILIES:
                node = _plugin_section(data, k)
                continue
            if not isinstance(node.get(k), dict):
                node[k] = {}
            node = node[k]
        node[keys[-1]] = value
    return data


def with_defaults(data: dict) -> dict:
    """Fill omitted plugin sections with their default plugin (when it is installed)."""
    data = dict(data)
    for family in SECTION_DEFAULTS:
        default = _default_plugin(family)
        if default is not None and data.get(family) is None:
            data[family] = {"name": default}
    return data


# ---------------------------------------------------------------------------------------------
# Validation and error text


def _nearest(word: str, allowed: list[str]) -> list[str]:
    if not allowed:  # difflib refuses n = 0
        return []
    return difflib.get_close_matches(word, allowed, n=len(allowed), cutoff=0.0) or allowed


def _fields_at(loc: tuple) -> list[str] | None:
    """Field names of the model that sits at ``loc`` (a path without the unknown key).

    Walks the schema: a plugin section is found through the tag pydantic puts in the location
    (``kernel.m4.h``) or, for a family with a single plugin (no union, no tag), directly;
    nested models (``run.monitor``) are followed field by field.
    """
    regs = registries()
    model: type[BaseModel] = config_model()
    rest = loc
    prefix: list[str] = []
    if loc and loc[0] in regs and loc[0] in model.model_fields:
        entries = regs[loc[0]].entries
        if len(loc) >= 2 and loc[1] in entries:
            model, rest = entries[loc[1]].cls.Params, loc[2:]
        elif len(entries) == 1:
            model, rest = next(iter(entries.values())).cls.Params, loc[1:]
        else:
            return None
        prefix = ["name"] if not rest else []
    for key in rest:
        f = model.model_fields.get(key)
        sub = f.annotation if f is not None else None
        if not (isinstance(sub, type) and issubclass(sub, BaseModel)):
            return None
        model = sub
    return prefix + list(model.model_fields)


def _format_error(err: dict, data: dict, source: str, lines: dict) -> str:
    regs = registries()
    loc = tuple(err["loc"])
    # Discriminated unions put the plugin name into the location: drop it for the user.
    if len(loc) >= 2 and loc[0] in regs and loc[1] in regs[loc[0]].entries:
        path = (loc[0],) + loc[2:]
    else:
        path = loc
    model_loc = loc[:-1]  # the model that holds the last key (_fields_at reads the tag)
    key = ".".join(str(p) for p in path) or "(top level)"
    line = lines.get(tuple(str(p) for p in path))
    where = f"{source}:{line}" if line else source
    kind = err["type"]
    if kind == "union_tag_invalid" or kind == "literal_error" and path[-1] == "name":
        family = path[0]
        given = err.get("ctx", {}).get("tag", err.get("input"))
        line = lines.get((family, "name"), lines.get((family,)))
        where = f"{source}:{line}" if line else source
        near = regs[family].nearest(_short(given))
        return (f"{where}: {family}.name: unknown {family} {_short(given)}; "
                f"registered: {', '.join(near)}")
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
    return f"{where}: {key}: {err['msg']} (got {_short(value)})"


def validate(data: dict, source: str = "<config>", lines: dict | None = None):
    """Validate a config mapping into the RunConfig model, or raise one UserError for all problems."""
    data = with_defaults(data)
    for family in FAMILIES:  # a bare plugin name is shorthand for {name: ...}
        if isinstance(data.get(family), str):
            data[family] = {"name": data[family]}
    try:
        # strict: a YAML true is not the integer 1, nor 1 the boolean true
        return config_model().model_validate(data, strict=True)
    except ValidationError as exc:
        problems = [_format_error(e, data, source, lines or {}) for e in exc.errors()]
        raise UserError(list(dict.fromkeys(problems))) from None


def load_config(path: str | Path, overrides: list[str] = ()):
    data, lines = load_yaml(path)
    # A value set by --set is not on the file's line: its errors name no line.
    for text in overrides:
        keys = tuple(parse_override(text)[0])
        lines = {p: n for p, n in lines.items() if p[:len(keys)] != keys}
    return validate(apply_overrides(data, list(overrides)), str(path), lines)


def to_dict(cfg) -> dict:
    """The resolved config as plain data (what config.yaml and the run hash are made of)."""
    return cfg.model_dump(mode="json")


def dump_yaml(cfg) -> str:
    return yaml.safe_dump(to_dict(cfg), sort_keys=False)
