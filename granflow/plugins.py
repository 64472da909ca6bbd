"""The plugin manager: entry-point discovery, merged registries, typed construction."""

from __future__ import annotations

import inspect
from collections.abc import Iterator, Mapping
from contextlib import suppress
from functools import cache
from importlib.metadata import EntryPoint, entry_points
from typing import Any

import pluggy

from . import hookspec
from .errors import GranflowError, PluginError, SceneError
from .params import parameters_of

ENTRY_POINT_GROUP = "granflow"

KINDS = {
    "force_law": "granflow_force_laws",
    "wall_model": "granflow_wall_models",
    "integrator": "granflow_integrators",
    "source": "granflow_sources",
    "controller": "granflow_controllers",
    "observer": "granflow_observers",
    "recorder": "granflow_recorders",
}


class Registry(Mapping[str, type]):
    """One kind's classes by name. A plugin may provide a ``"module:Class"`` reference
    instead of a class: it is imported when first looked up, so that a command that never
    builds the class never pays for its imports, and one that cannot be imported is kept
    in ``broken`` under its plugin's entry point."""

    def __init__(
        self,
        kind: str,
        entries: dict[str, type | str],
        owners: dict[str, str],
        broken: dict[str, str],
    ) -> None:
        self.kind, self._entries, self._owners, self._broken = kind, entries, owners, broken

    def __getitem__(self, name: str) -> type:
        entry = self._entries[name]
        if isinstance(entry, str):
            try:
                entry = self._entries[name] = EntryPoint(name, entry, "").load()
            except Exception as exc:  # a plugin's import may raise anything
                owner, problem = self._owners[name], f"{name!r} = {entry}: {_one_line(exc)}"
                known = self._broken.get(owner)
                if known is None or problem not in known:
                    self._broken[owner] = f"{known}; {problem}" if known else problem
                raise PluginError(f"plugin {owner}: {self.kind} {problem}") from None
        return entry

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def loadable(self) -> dict[str, type]:
        """Every class that can be imported; the others are left out, kept in ``broken``."""
        loaded = {}
        for name in self:
            with suppress(PluginError):
                loaded[name] = self[name]
        return loaded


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
                self.register(_plugin_of(entry.load()), name=entry.name)
            except Exception as exc:  # a plugin's import may raise anything
                self.broken[label] = _one_line(exc)
            else:
                self._entry_points[entry.name] = label

    @property
    def hook(self) -> Any:
        return self.pm.hook

    def register(self, plugin: object, name: str | None = None) -> None:
        """Register a module or object holding ``@hookimpl`` functions; one that pluggy
        refuses, or that holds no hook at all, is refused and leaves nothing behind."""
        try:
            self.pm.register(plugin, name=name)
        except (ValueError, pluggy.PluginValidationError) as exc:
            raise PluginError(_one_line(exc)) from exc
        try:
            self.pm.check_pending()
        except pluggy.PluginValidationError as exc:
            self.pm.unregister(plugin)
            raise PluginError(f"plugin hook not in granflow's hookspecs: {exc}") from exc
        if not self.pm.get_hookcallers(plugin):
            self.pm.unregister(plugin)
            raise PluginError(f"{name or plugin!r} provides no granflow hook{_hint(plugin)}")

    def registry(self, kind: str) -> Registry:
        """Every class of one kind ('force_law', ...) by name, over all plugins."""
        hook = getattr(self.pm.hook, KINDS[kind])
        merged: dict[str, type | str] = {}
        owners: dict[str, str] = {}
        for impl in reversed(hook.get_hookimpls()):
            owner = self._entry_points.get(impl.plugin_name, impl.plugin_name)
            for name, cls in (impl.function() or {}).items():
                if name in merged and merged[name] != cls:
                    raise PluginError(
                        f"{kind} {name!r} is provided by both {owners[name]} and {owner}"
                    )
                merged[name], owners[name] = cls, owner
        return Registry(kind, merged, owners, self.broken)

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
        cls = available[name]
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


def _one_line(exc: BaseException) -> str:
    """An error as one line, with its type unless granflow raised it on purpose."""
    text = str(exc) if isinstance(exc, GranflowError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())


@cache
def default_manager() -> PluginManager:
    """The process-wide manager with every installed plugin loaded."""
    return PluginManager()
