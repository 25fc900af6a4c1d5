"""One registry per plugin family, filled from entry points.

Every plugin, built-in or third-party, is a class with a ``name``, a one-line ``description``
and a pydantic ``Params`` model, published under one of the entry-point groups below. The
built-in plugins are declared in sphlab's own pyproject.toml, so they load exactly like anyone
else's; nothing in the engine names an individual plugin.
"""

from __future__ import annotations

import difflib
import inspect
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict

from .errors import PluginError


class Params(BaseModel):
    """Base of every plugin's parameter model: unknown keys are errors, values are checked."""

    model_config = ConfigDict(extra="forbid", frozen=True)


# The plugin contract's version: bumped whenever a hook a plugin implements or calls changes, with
# a line in CONTRACT_CHANGES saying what a plugin written for the version before must change.
PLUGIN_API = 2
CONTRACT_CHANGES = {
    1: "the contract of sphlab 0.8, docs/plugins.md: among others Scene.set_walls(st, t0, t1) "
       "and Scene.measure(run), which took (st, t) and (samples, nu) in sphlab 0.2",
    2: "sphlab 0.11: a scheme's Params derive from sphlab.schemes.SchemeParams (dt, rho0, "
       "relax_steps, skin; relax_steps defaults to 100, the engine took 0 without it), which "
       "the engine reads without a fallback; the rest is 1's",
}


def compiled_floats(values: tuple) -> tuple:
    """A plugin's :meth:`Plugin.compiled_params` as floats, a named tuple kept as its own type
    (its fields are what its compiled functions read), so that numba types them one way per
    plugin whatever numbers a config gives."""
    floats = (float(v) for v in values)
    return type(values)(*floats) if hasattr(values, "_fields") else tuple(floats)


def numbers_mismatch(plugin, plugins: dict) -> str | None:
    """Why ``plugin``'s compiled numbers do not fit the compiled functions it inherits: a
    subclass whose :meth:`Plugin.compiled_params` returns a plain tuple, or a named tuple
    without some fields, where the class that defines those functions returns the named tuple
    they were written for (``super().compiled_params(plugins) + (x,)`` is a plain tuple).
    None when they fit; numba would otherwise stop at the first call with a TypingError from
    inside a loop."""
    cls = type(plugin)
    for name in _compiled_functions(cls):
        owner = next(b for b in cls.__mro__ if name in vars(b))
        if owner is cls or not (isinstance(owner, type) and issubclass(owner, Plugin)):
            continue  # its own function, or a mixin's: written for its own numbers
        if owner.compiled_params is cls.compiled_params:
            continue
        try:
            theirs = owner.compiled_params(plugin, plugins)
        except Exception:  # the owner's numbers need parameters this plugin does not have
            continue
        if not hasattr(theirs, "_fields"):
            continue
        mine = plugin.compiled_params(plugins)
        missing = [f for f in theirs._fields if f not in getattr(mine, "_fields", ())]
        if missing:
            got = (f"{type(mine).__name__}{tuple(mine._fields)}" if hasattr(mine, "_fields")
                   else f"a plain tuple of {len(mine)}")
            return (f"{plugin.family} {plugin.name!r} ({cls.__qualname__}): compiled_params "
                    f"returns {got}, but its compiled {name!r} comes from {owner.__qualname__}, "
                    f"written for {type(theirs).__name__}'s fields {', '.join(missing)}; return "
                    f"a NamedTuple with those fields and yours (docs/plugins.md)")
    return None


def refuse_mismatched_numbers(plugins: dict) -> None:
    """:func:`numbers_mismatch` for each of a run's plugins, as one-line PluginErrors (a
    compiled_params that raises is one too)."""
    for family, plugin in plugins.items():
        try:
            why = numbers_mismatch(plugin, plugins)
        except Exception as exc:
            raise PluginError(f"{family} {plugin.name!r}: compiled_params() raised "
                              f"{type(exc).__name__}: {exc}") from exc
        if why:
            raise PluginError(why)


def _compiled_functions(cls) -> dict:
    """The numba-compiled functions a plugin class carries (``pair``, ``project``, ...)."""
    return {k: v for k in dir(cls) if getattr(v := getattr(cls, k, None), "py_func", None)}


class Plugin:
    """Base of all plugins. Subclasses set ``name``, ``description`` and ``Params``, and may
    declare ``plugin_api``, the contract version they were written for (default: this one)."""

    family: ClassVar[str] = ""
    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type[Params]] = Params
    # What every plugin of the family's Params must derive from (the fields the engine reads)
    params_base: ClassVar[type[Params]] = Params
    plugin_api: ClassVar[int] = PLUGIN_API

    def __init__(self, params: Params | None = None):
        self.params = params if params is not None else self.Params()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"

    def compiled_params(self, plugins: dict) -> tuple[float, ...]:
        """The numbers this plugin's compiled functions read, as a tuple of floats, or a
        ``typing.NamedTuple`` of floats so that they read them by name.

        A compiled function of a plugin (a wall model's ``project``, a viscosity operator's
        ``pair``) receives it as its last argument, ``prm``, and reads ``prm.keep`` (a named
        tuple) or ``prm[0]``, ``prm[1]``, ... in the order given here. The values are run-time
        arguments, not part of the compiled code: one compiled loop (and one entry in numba's
        disk cache) serves every value.
        ``plugins`` (family -> instance) gives the run's other plugins, for values that depend
        on them (e.g. lengths in units of the kernel's h). The default: no numbers.
        """
        return ()

    def check(self, plugins: dict) -> list[str]:
        """Problems of this plugin alongside the run's others (``plugins``: family -> instance).

        For what one Params model cannot see on its own, e.g. a scene's periodic length against
        the kernel's support. ``sphlab.run.assemble`` calls it for every plugin of a config, so
        ``sphlab validate``, ``sphlab run`` and a study's validation all report the problems,
        before anything runs. Each string is one line naming the dotted key, its value and what
        is allowed, e.g. ``"scene.length: 4 is too short for kernel 'm4': the periodic length
        must be at least 2 (kernel radius 2 + neighbour skin 0.3) = 4.6; ..."``.
        The default finds none.
        """
        return []


@dataclass
class Entry:
    cls: type[Plugin]
    origin: str  # "distribution x.y (entry point name = module:attr)"


@dataclass
class Registry:
    """Name -> plugin class for one family."""

    family: str
    group: str
    entries: dict[str, Entry] = field(default_factory=dict)

    def add(self, cls: type[Plugin], origin: str) -> None:
        if not cls.name:
            raise PluginError(f"{origin}: plugin class {cls.__qualname__} has no name")
        if cls.name in self.entries:
            prior = self.entries[cls.name].origin
            raise PluginError(
                f"two {self.family} plugins are named {cls.name!r}: {prior} and {origin}"
            )
        self.entries[cls.name] = Entry(cls, origin)

    def names(self) -> list[str]:
        return sorted(self.entries)

    def nearest(self, name: str) -> list[str]:
        """Registered names, the closest to ``name`` first."""
        close = difflib.get_close_matches(name, self.names(), n=len(self.entries), cutoff=0.0)
        return close or self.names()

    def get(self, name: str) -> type[Plugin]:
        return self.entries[name].cls

    def create(self, section: BaseModel) -> Plugin:
        """Instantiate the plugin a validated config section names."""
        cls = self.get(section.name)
        values = section.model_dump(exclude={"name"})
        return cls(cls.Params(**values))


# family -> entry-point group. The order is the order of a config file's sections.
FAMILIES: dict[str, str] = {
    "scene": "sphlab.scenes",
    "scheme": "sphlab.schemes",
    "kernel": "sphlab.kernels",
    "wall_model": "sphlab.wall_models",
    "viscosity": "sphlab.viscosity",
    "orientation": "sphlab.orientations",
}

_REGISTRIES: dict[str, Registry] | None = None


def _entry_points(group: str):
    return metadata.entry_points(group=group)


def load_group(group: str, family: str) -> Registry:
    reg = Registry(family, group)
    for ep in sorted(_entry_points(group), key=lambda e: (e.dist.name if e.dist else "", e.name)):
        dist = f"{ep.dist.name} {ep.dist.version}" if ep.dist else "unknown distribution"
        origin = f"{dist} (entry point {ep.name} = {ep.value})"
        try:
            cls = ep.load()
        except Exception as exc:  # a third party's import error must name its source
            raise PluginError(f"{origin} failed to import: {type(exc).__name__}: {exc}") from exc
        if not (isinstance(cls, type) and issubclass(cls, Plugin)):
            raise PluginError(f"{origin} is not a sphlab Plugin class")
        if cls.family and cls.family != family:
            raise PluginError(f"{origin} is a {cls.family} plugin in the {family} group {group}")
        if cls.name != ep.name:
            raise PluginError(f"{origin}: the entry point is named {ep.name!r} but the plugin {cls.name!r}")
        check_contract(cls, origin)
        reg.add(cls, origin)
    return reg


def _args(sig: inspect.Signature) -> str:
    """A signature's parameter names, without annotations: (self, st, t0, t1)."""
    return "(" + ", ".join(str(p.replace(annotation=p.empty, default=p.empty))
                           for p in sig.parameters.values()) + ")"


def _stale_params(cls: type[Plugin]) -> str | None:
    """Why the class's Params do not derive from its family's ``params_base``, or None."""
    base = cls.params_base
    if isinstance(cls.Params, type) and issubclass(cls.Params, base):
        return None
    return (f"its Params {getattr(cls.Params, '__name__', cls.Params)!r} do not derive from "
            f"{base.__module__}.{base.__qualname__}")


def _stale_hook(cls: type[Plugin]) -> str | None:
    """The first method the class overrides that cannot take its base's arguments."""
    for name, fn in vars(cls).items():
        if name.startswith("_") or not inspect.isfunction(fn):
            continue
        base = next((b for b in cls.__mro__[1:] if name in vars(b)), None)
        if base is None or not inspect.isfunction(vars(base)[name]):
            continue
        want = inspect.signature(vars(base)[name])
        args = [p for p in want.parameters.values()
                if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) and p.default is p.empty]
        try:
            inspect.signature(fn).bind(*[None] * len(args))
        except TypeError:
            return f"{name}{_args(inspect.signature(fn))} cannot take {base.__name__}.{name}{_args(want)}"
    return None


def check_contract(cls: type[Plugin], origin: str) -> None:
    """Refuse, in one line, a plugin written for another contract: a declared ``plugin_api``
    other than this sphlab's, or a hook whose arguments are not the base class's."""
    declared = getattr(cls, "plugin_api", PLUGIN_API)
    if declared != PLUGIN_API:
        now = CONTRACT_CHANGES.get(PLUGIN_API, "")
        side = "newer than" if isinstance(declared, int) and declared > PLUGIN_API else "older than"
        raise PluginError(f"{origin} was written for sphlab plugin API {declared}, {side} this "
                          f"sphlab's {PLUGIN_API} ({now})")
    stale = _stale_hook(cls) or _stale_params(cls)
    if stale:
        raise PluginError(f"{origin} does not fit sphlab plugin API {PLUGIN_API}: {stale} "
                          f"({CONTRACT_CHANGES[PLUGIN_API]})")


def registries(reload: bool = False) -> dict[str, Registry]:
    """All families, discovered once per process."""
    global _REGISTRIES
    if _REGISTRIES is None or reload:
        regs = {family: load_group(group, family) for family, group in FAMILIES.items()}
        if not regs["kernel"].entries:
            raise PluginError(
                "no kernel plugins found: sphlab's own entry points are missing. "
                "Install the package (pip install -e .) rather than running it from the source tree."
            )
        _REGISTRIES = regs
    return _REGISTRIES


def registry(family: str) -> Registry:
    return registries()[family]


def describe_params(cls: type[Plugin]) -> list[dict[str, Any]]:
    """The parameters of a plugin, for `sphlab plugins`."""
    out = []
    for key, f in cls.Params.model_fields.items():
        out.append({"key": key, "type": getattr(f.annotation, "__name__", str(f.annotation)),
                    "default": f.default, "help": f.description or ""})
    return out
