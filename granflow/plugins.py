"""The plugin manager: entry-point discovery, merged registries, typed construction, and
the one table of the kinds of plugin (``KINDS``)."""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from functools import cache
from importlib.metadata import entry_points
from typing import Any

import pluggy

from . import hookspec
from .errors import PluginError, SceneError
from .interfaces import Controller, ForceLaw, Integrator, Observer, Source, WallModel
from .params import parameters_of
from .registry import Registry, one_line, unfit

ENTRY_POINT_GROUP = "granflow"


@dataclass(frozen=True)
class Kind:
    """A kind of plugin: the hook that provides its classes by name, the base class each of
    them subclasses, and the scene section that names them. A section holds one
    ``[section.NAME]`` table per plugin, or, with ``key``, one ``[section]`` table whose
    ``key`` names the plugin and whose keys besides the core's are its parameters;
    ``section`` None: scenes do not name this kind."""

    hook: str
    base: type
    section: str | None = None
    key: str | None = None


# Every kind, in the order a scene's plugins are checked: a new kind is one entry here (with
# its hook in ``granflow.hookspec`` and its base class in ``granflow.interfaces``).
KINDS: dict[str, Kind] = {
    "force_law": Kind("granflow_force_laws", ForceLaw, "forces"),
    "wall_model": Kind("granflow_wall_models", WallModel, "walls", key="model"),
    "integrator": Kind("granflow_integrators", Integrator, "integrator", key="name"),
    "source": Kind("granflow_sources", Source, "sources"),
    "controller": Kind("granflow_controllers", Controller, "controllers"),
    "observer": Kind("granflow_observers", Observer, "observers"),
    "recorder": Kind("granflow_recorders", Observer),  # named in a scene as observers
}
# The scene sections of ``[section.NAME]`` plugin tables.
PLUGIN_SECTIONS = tuple(k.section for k in KINDS.values() if k.section and k.key is None)


class PluginManager:
    """A pluggy manager with granflow's hookspecs and merged provider registries.

    ``broken`` holds, by entry point (``"name = value"``), the one-line error of every
    plugin that could not be loaded; the others work without it.
    """

    def __init__(self, load_entry_points: bool = True) -> None:
        self.pm = pluggy.PluginManager(hookspec.PROJECT)
        self.pm.add_hookspecs(hookspec)
        self.broken: dict[str, str] = {}
        self._entry_points: dict[str, str] = {}  # plugin name -> "name = value"
        if load_entry_points:
            self._load_entry_points()

    def _load_entry_points(self) -> None:
        """Register what each entry point of the group names; keep the failures apart."""
        for entry in entry_points(group=ENTRY_POINT_GROUP):
            label = f"{entry.name} = {entry.value}"
            try:
                problem = self._admit(_plugin_of(entry.load()), entry.name)
            except Exception as exc:  # a plugin's import may raise anything
                problem = one_line(exc)
            if problem:
                self.broken[label] = problem
            else:
                self._entry_points[entry.name] = label

    @property
    def hook(self) -> Any:
        return self.pm.hook

    def register(self, plugin: object, name: str | None = None) -> None:
        """Register a module or object holding ``@hookimpl`` functions, each verified against
        its hook's spec. One that implements a hook granflow does not have (a misspelling),
        takes an argument its hook's spec lacks, holds a ``granflow_`` function not marked as
        a hook or no hook at all, or provides a class that does not fit its kind (no subclass
        of its base class, or an abstract method left out) is refused, in one line naming it,
        and leaves nothing behind."""
        problem = self._admit(plugin, name)
        if problem:
            raise PluginError(f"plugin {name or _name_of(plugin)}: {problem}")

    def _admit(self, plugin: object, name: str | None) -> str | None:
        """Register ``plugin``, or say in one line why not (and leave nothing behind)."""
        try:
            self.pm.register(plugin, name=name)  # verifies each hook's arguments by its spec
        except pluggy.PluginValidationError as exc:
            return _spec_refusal(exc)
        except ValueError as exc:  # the name, or the plugin, is registered already
            return one_line(exc)
        problem = self._unknown_hooks(plugin) or self._misfit(plugin)
        if problem:
            self.pm.unregister(plugin)
        return problem

    def _unknown_hooks(self, plugin: object) -> str | None:
        """Why the hooks ``plugin`` implements are not granflow's, in one line: hooks with no
        spec (``check_pending`` for this plugin alone, optional hooks included: granflow's
        specs are all in one module, so a hook without one is a misspelling), ``granflow_``
        functions not marked ``@hookimpl`` (pluggy would pass over them), or no hook at all."""
        callers = self.pm.get_hookcallers(plugin) or []
        unknown = sorted(caller.name for caller in callers if not caller.has_spec())
        if unknown:
            hooks = sorted(n for n, c in vars(self.pm.hook).items() if c.has_spec())
            return f"{', '.join(unknown)}: no such granflow hook (the hooks: {', '.join(hooks)})"
        implemented = {caller.name for caller in callers}
        unmarked = sorted(
            attr
            for attr in dir(plugin)
            if attr.startswith(f"{hookspec.PROJECT}_")
            and attr not in implemented
            and callable(getattr(plugin, attr, None))
        )
        if unmarked:
            return f"{', '.join(unmarked)}: not marked @granflow.hookimpl"
        return None if callers else f"provides no granflow hook{_hint(plugin)}"

    def _misfit(self, plugin: object) -> str | None:
        """Why the first class ``plugin``'s providers return that does not fit its kind, or a
        provider's failure, in one line; None when all fit. References (``"module:Class"``)
        are checked when they are imported."""
        for kind, spec in KINDS.items():
            for impl in getattr(self.pm.hook, spec.hook).get_hookimpls():
                if impl.plugin is not plugin:
                    continue
                try:
                    provided = impl.function() or {}
                    entries = [(n, e) for n, e in provided.items() if not isinstance(e, str)]
                except Exception as exc:  # a plugin's hook may raise anything
                    return f"{spec.hook}: {one_line(exc)}"
                for entry_name, entry in entries:
                    problem = unfit(spec.base, kind, entry_name, entry)
                    if problem:
                        return problem
        return None

    def provided(self, hook: str) -> list[tuple[str, dict[Any, Any]]]:
        """Every plugin's answer to the provider ``hook``, in registration order, with the
        plugin as a refusal names it (its entry point)."""
        impls = getattr(self.pm.hook, hook).get_hookimpls()  # pluggy calls them reversed
        return [
            (self._entry_points.get(impl.plugin_name, impl.plugin_name), impl.function() or {})
            for impl in impls
        ]

    def registry(self, kind: str) -> Registry:
        """Every class of one kind ('force_law', ...) by name, over all plugins."""
        merged: dict[str, type | str] = {}
        owners: dict[str, str] = {}
        for owner, provided in self.provided(KINDS[kind].hook):
            for name, cls in provided.items():
                if name in merged and merged[name] != cls:
                    raise PluginError(
                        f"{kind} {name!r} is provided by both {owners[name]} and {owner}"
                    )
                merged[name], owners[name] = cls, owner
        return Registry(kind, KINDS[kind].base, merged, owners, self.broken)

    def _broken_note(self) -> str:
        """For an unknown name: the plugins that could not be loaded and might provide it."""
        if not self.broken:
            return ""
        return "; not loaded: " + "; ".join(f"{k} ({v})" for k, v in self.broken.items())

    def create(self, kind: str, name: str, params: dict[str, Any], field: str) -> Any:
        """Instantiate plugin ``name`` with the scene's parameters, naming bad fields.

        A class that declares its parameters (``granflow.params.declare``) has them
        converted and checked by the declarations; any other is checked against its
        signature."""
        available = self.registry(kind)
        if name not in available:
            known = ", ".join(sorted(available)) or "none"
            reason = f"unknown {kind.replace('_', ' ')} (known: {known}){self._broken_note()}"
            raise SceneError(field, name, reason)
        try:
            cls = available[name]
        except PluginError as exc:  # its plugin provides it, but it cannot be used
            raise SceneError(field, name, str(exc)) from None
        signature = inspect.signature(cls)
        accepts_any = any(p.kind is p.VAR_KEYWORD for p in signature.parameters.values())
        valid = ", ".join(parameters_of(cls) or signature.parameters) or "none"
        for key, value in params.items():
            if key not in signature.parameters and not accepts_any:
                raise SceneError(f"{field}.{key}", value, f"unknown parameter (valid: {valid})")
        for p in signature.parameters.values():
            named = p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
            if named and p.default is p.empty and p.name not in params:
                raise SceneError(f"{field}.{p.name}", None, "missing")
        try:
            return cls(**params)
        except SceneError as exc:
            raise SceneError(f"{field}.{exc.field}", exc.value, exc.reason) from None
        except (TypeError, ValueError) as exc:  # a plugin that checks its values its own way
            raise SceneError(field, params, f"{type(exc).__name__}: {exc}") from None


def _plugin_of(target: object) -> object:
    """What an entry point names, as registered: a class is instantiated once, a module or
    an instance is registered as it is."""
    return target() if inspect.isclass(target) else target


def _spec_refusal(exc: pluggy.PluginValidationError) -> str:
    """pluggy's refusal of an implementation its hook's spec does not allow, in one line,
    without its repetition of the plugin's name."""
    lines = [" ".join(line.split()) for line in str(exc).splitlines()]
    if len(lines) > 1 and lines[0].startswith("Plugin "):
        hook = lines[0].partition(" for ")[2]  # "hook 'granflow_force_laws'"
        lines = [hook, *lines[1:]] if hook else lines[1:]
    return "; ".join(lines)


def _name_of(plugin: object) -> str:
    """A plugin registered without a name, as a message names it."""
    return getattr(plugin, "__name__", None) or type(plugin).__name__


def _hint(plugin: object) -> str:
    """For a module without hooks: the plugin classes it defines, as an entry point names them."""
    if not inspect.ismodule(plugin):
        return ""
    classes = [
        f"{plugin.__name__}:{name}"
        for name, cls in vars(plugin).items()
        if inspect.isclass(cls)
        and cls.__module__ == plugin.__name__
        and any(hasattr(getattr(cls, attr), f"{hookspec.PROJECT}_impl") for attr in dir(cls))
    ]
    return (
        f"; to register a plugin class it defines, name it: {', '.join(classes)}" if classes else ""
    )


@cache
def default_manager() -> PluginManager:
    """The process-wide manager with every installed plugin loaded."""
    return PluginManager()
