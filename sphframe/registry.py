"""Plugin registry: methods registered by name, each declaring its parameters.

A plugin is a class with a ``kind`` (kernel, correction, boundary, excitation,
geometry, eos, viscosity, integrator, probe, validation), a ``name`` and a tuple of
:class:`Param` declarations (type, default, bounds, one-line description).
Built-ins live in the top-level ``plugins`` package; third-party plugins are
loaded from the entry-point group ``sphframe.plugins`` (each entry point names
a module or a plugin class; importing it registers its plugins).

The style follows SPlisHSPlasH's method registry: every method is found by
name and declares its parameters with a description and bounds, so the
configuration can be validated before any compute.
"""
from __future__ import annotations

import difflib
import importlib
import math
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Callable, ClassVar, Iterable, Sequence

KINDS: tuple[str, ...] = (
    "kernel",
    "correction",
    "boundary",
    "excitation",
    "geometry",
    "eos",
    "viscosity",
    "integrator",
    "probe",
    "validation",
)

ENTRY_POINT_GROUP = "sphframe.plugins"


class ConfigError(ValueError):
    """A configuration value is wrong; raised before any compute."""


class UnknownPluginError(ConfigError):
    """A plugin name that is not registered for its kind."""


@dataclass(frozen=True)
class Param:
    """One declared plugin parameter.

    ``type`` is one of float, int, bool, str, list. ``low``/``high`` are
    inclusive bounds unless ``low_open``/``high_open``; ``choices`` restricts
    a string. A number must be finite: NaN and infinities are refused.
    """

    name: str
    type: type
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None

    def allowed(self) -> str:
        """Human-readable statement of the allowed values."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.low is None and self.high is None:
            return f"any {self.type.__name__}"
        lo = "" if self.low is None else f"{self.low} {'<' if self.low_open else '<='} "
        hi = "" if self.high is None else f" {'<' if self.high_open else '<='} {self.high}"
        return f"{self.type.__name__} with {lo}{self.name}{hi}"

    def check(self, value: Any, key: str) -> Any:
        """Return ``value`` coerced to the declared type, or raise ConfigError naming ``key``."""
        what = f"{self.description}; allowed: {self.allowed()}"
        if self.type is bool:
            if not isinstance(value, bool):
                raise ConfigError(f"{key} = {value!r} is not a bool ({what})")
            return value
        if self.type in (int, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(f"{key} = {value!r} is not a number ({what})")
            if value != value:  # NaN
                raise ConfigError(f"{key} = nan is not allowed ({what})")
            if math.isinf(value):  # an infinite period, end time or viscosity would run forever or divide by it
                raise ConfigError(f"{key} = {value!r} is not finite ({what})")
            if self.type is int and float(value) != int(value):
                raise ConfigError(f"{key} = {value!r} is not an integer ({what})")
            value = self.type(value)
            if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
                raise ConfigError(f"{key} = {value!r} is out of bounds ({what})")
            if self.high is not None and (value > self.high or (self.high_open and value == self.high)):
                raise ConfigError(f"{key} = {value!r} is out of bounds ({what})")
            return value
        if self.type is str:
            if not isinstance(value, str):
                raise ConfigError(f"{key} = {value!r} is not a string ({what})")
            if self.choices is not None and value not in self.choices:
                raise ConfigError(f"{key} = {value!r} is not allowed ({what})")
            return value
        if self.type is list:
            if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
                raise ConfigError(f"{key} = {value!r} is not a list ({what})")
            return list(value)
        return value


class Plugin:
    """Base class of every plugin: build-time object holding validated parameters.

    Subclasses set ``kind``, ``name``, ``params`` and a docstring that states the
    formula and its source. ``self.p`` maps parameter names to validated values.
    """

    kind: ClassVar[str] = ""
    name: ClassVar[str] = ""
    params: ClassVar[tuple[Param, ...]] = ()
    # appended to the error for a key the plugin does not declare (e.g. how else to reach what was meant)
    unknown_key_hint: ClassVar[str] = ""
    # what the plugin may add to the fluid's energy outside the balance of sphframe/energy.py (it moves
    # particles or changes densities without a force, or its force does work that no store holds): a
    # fraction of M (g d + v_ref^2), plus a multiple of the energy E_wall(0) the walls store at the start;
    # the guard allows both on top of run.guard_energy_tolerance, with the reason given here
    energy_allowance: ClassVar[float] = 0.0
    energy_allowance_of_store: ClassVar[float] = 0.0
    energy_allowance_reason: ClassVar[str] = ""

    def __init__(self, **values: Any) -> None:
        self.p: dict[str, Any] = self.validate(values, prefix=self.kind)

    @classmethod
    def validate(cls, values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
        """Check ``values`` against the declared params; fill defaults; reject unknown keys."""
        declared = {p.name: p for p in cls.params}
        out: dict[str, Any] = {}
        for key in values:
            if key in ("name", "_target_"):
                continue
            if key not in declared:
                near = difflib.get_close_matches(key, declared, n=1)
                hint = f"; did you mean {near[0]!r}?" if near else ""
                # a scene that sets e.g. excitation.theta0 for its roll keeps it when the group is swapped
                hint += (f"; if a scene or preset sets it for another {cls.kind}, remove it with "
                         f"~{prefix}.{key}") if prefix else ""
                hint += f"; {cls.unknown_key_hint}" if cls.unknown_key_hint else ""
                allowed = ", ".join(sorted(declared)) or "(none)"
                raise ConfigError(
                    f"{prefix}.{key} is not a parameter of {cls.kind} {cls.name!r}; "
                    f"allowed: {allowed}{hint}"
                )
        for p in cls.params:
            value = values.get(p.name, p.default)
            out[p.name] = p.check(value, f"{prefix}.{p.name}" if prefix else p.name)
        unread, by, allowed = cls.unread_params(out)
        for key in unread:
            if key in values:  # given, it would go unused
                raise ConfigError(f"{prefix + '.' if prefix else ''}{key} = {values[key]!r} is unused by {by}; "
                                  f"allowed: {allowed}")
        return out

    @classmethod
    def unread_params(cls, p: dict[str, Any]) -> tuple[tuple[str, ...], str, str]:
        """The declared parameters that the checked values ``p`` leave unread (a probe on a wall reads no
        x), what leaves them unread and what is allowed instead; a value given for one is an error."""
        return (), "", ""

    def stability_hint(self, check: str, selected: Sequence[str] = ()) -> str:
        """What this plugin, as configured, knows about a run the stability guard stopped on ``check``
        (e.g. 'outside the tank'), the run built from the plugins named ``selected``: a setting to try
        and where it was measured; '' when it knows nothing."""
        return ""

    @classmethod
    def describe(cls) -> str:
        """One block of text: ``kind/name``, the docstring's first paragraph (its formula and source) and
        one line per parameter: name, default, what is allowed, description."""
        summary = " ".join((cls.__doc__ or "").strip().split("\n\n")[0].split())
        lines = [f"{cls.kind}/{cls.name}: {summary}"]
        for p in cls.params:
            lines.append(f"  {p.name} = {p.default!r}  [{p.allowed()}]  {p.description}")
        shares = ([f"{cls.energy_allowance:g} of M (g d + v_ref^2)"] if cls.energy_allowance > 0 else []) + (
            [f"{cls.energy_allowance_of_store:g} E_wall(0)"] if cls.energy_allowance_of_store > 0 else [])
        if shares:
            lines.append(f"  energy guard allowance: {' + '.join(shares)} ({cls.energy_allowance_reason})")
        return "\n".join(lines)


_REGISTRY: dict[str, dict[str, type[Plugin]]] = {k: {} for k in KINDS}
_LOADED = False


def register(cls: type[Plugin]) -> type[Plugin]:
    """Class decorator: register ``cls`` under ``cls.kind`` and ``cls.name``."""
    if cls.kind not in _REGISTRY:
        raise ValueError(f"plugin {cls.__name__}: unknown kind {cls.kind!r}; kinds are {', '.join(KINDS)}")
    if not cls.name:
        raise ValueError(f"plugin {cls.__name__} has no name")
    _REGISTRY[cls.kind][cls.name] = cls
    return cls


def load_plugins() -> None:
    """Import the built-in plugins and every entry point in group ``sphframe.plugins`` (once)."""
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    importlib.import_module("plugins")
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        obj = ep.load()
        if isinstance(obj, type) and issubclass(obj, Plugin) and obj.name not in _REGISTRY.get(obj.kind, {}):
            register(obj)


def reload_entry_points() -> None:
    """Force a new scan of the entry points (used after installing a plugin at run time)."""
    global _LOADED
    _LOADED = False
    importlib.invalidate_caches()
    load_plugins()


def _kind_table(kind: str) -> dict[str, type[Plugin]]:
    """The registered plugins of ``kind`` by name; a kind that is not known raises with the kinds."""
    load_plugins()
    if kind not in _REGISTRY:
        raise ConfigError(f"plugin kind {kind!r} is not known; allowed: {', '.join(KINDS)}"
                          f"{closest_match(kind, KINDS)}")
    return _REGISTRY[kind]


def names(kind: str) -> list[str]:
    """Registered plugin names of ``kind``, sorted."""
    return sorted(_kind_table(kind))


def closest_match(name: str, options: Iterable[str]) -> str:
    """``"; closest match: 'X'"`` for the option nearest ``name`` (difflib), for an error message."""
    near = difflib.get_close_matches(str(name), list(options), n=1, cutoff=0.0)
    return f"; closest match: {near[0]!r}" if near else ""


def describe(selectors: Sequence[str] = ()) -> str:
    """Every registered plugin of the kinds ``selectors`` names (``kernel``) or the one plugin it names
    (``kernel/wendland_c2``), each as ``Plugin.describe`` gives it, blocks apart by a blank line; no
    selector: every kind. A kind or name that is not registered raises with the allowed ones."""
    blocks = []
    for selector in selectors or KINDS:
        kind, _, name = selector.partition("/")
        for plugin in [name] if name else names(kind):
            blocks.append(get(kind, plugin).describe())
    return "\n\n".join(blocks)


def get(kind: str, name: str, key: str | None = None) -> type[Plugin]:
    """Look up a plugin class; unknown names raise with the registered names and the closest match."""
    table = _kind_table(kind)
    if not isinstance(name, str):
        raise UnknownPluginError(
            f"{key or kind} = {name!r} is not a plugin name; allowed: the name of a registered {kind}, one of "
            f"{', '.join(sorted(table))}"
        )
    if name not in table:
        raise UnknownPluginError(
            f"{key or kind} = {name!r} is not a registered {kind}; "
            f"registered: {', '.join(sorted(table))}{closest_match(name, table)}"
        )
    return table[name]


def build(kind: str, cfg: dict[str, Any] | None, key: str | None = None) -> Plugin:
    """Instantiate the plugin named ``cfg['name']`` with the rest of ``cfg`` as parameters."""
    cfg = dict(cfg or {})
    if "name" not in cfg:
        raise ConfigError(f"{key or kind}.name is missing; registered {kind} plugins: {', '.join(names(kind))}")
    cls = get(kind, cfg["name"], key=f"{key or kind}.name")
    obj = cls.__new__(cls)
    obj.p = cls.validate(cfg, prefix=key or kind)
    init: Callable[[], None] | None = getattr(obj, "setup", None)
    if init is not None:
        init()
    return obj
