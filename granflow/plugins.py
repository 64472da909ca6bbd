"""The plugin manager: entry-point discovery, merged registries, typed construction."""

from __future__ import annotations

import inspect
from functools import cache
from typing import Any

import pluggy

from . import hookspec
from .errors import PluginError, SceneError
from .params import parameters_of

ENTRY_POINT_GROUP = "granflow"

KINDS = {
    "force_law": "granflow_force_laws",
    "wall_model": "granflow_wall_models",
    "integrator": "granflow_integrators",
    "source": "granflow_sources",
    "observer": "granflow_observers",
}


class PluginManager:
    """A pluggy manager with granflow's hookspecs and merged provider registries."""

    def __init__(self, load_entry_points: bool = True) -> None:
        self.pm = pluggy.PluginManager(hookspec.PROJECT)
        self.pm.add_hookspecs(hookspec)
        if load_entry_points:
            self.pm.load_setuptools_entrypoints(ENTRY_POINT_GROUP)
        self._check()

    def _check(self) -> None:
        try:
            self.pm.check_pending()
        except pluggy.PluginValidationError as exc:
            raise PluginError(f"plugin hook not in granflow's hookspecs: {exc}") from exc

    @property
    def hook(self) -> Any:
        return self.pm.hook

    def register(self, plugin: object, name: str | None = None) -> None:
        """Register a module or object holding ``@hookimpl`` functions."""
        try:
            self.pm.register(plugin, name=name)
        except ValueError as exc:
            raise PluginError(str(exc)) from exc
        self._check()

    def registry(self, kind: str) -> dict[str, type]:
        """Every class of one kind ('force_law', ...) by name, over all plugins."""
        hook = getattr(self.pm.hook, KINDS[kind])
        merged: dict[str, type] = {}
        owners: dict[str, str] = {}
        for impl in reversed(hook.get_hookimpls()):
            provided = impl.function() or {}
            for name, cls in provided.items():
                if name in merged and merged[name] is not cls:
                    raise PluginError(
                        f"{kind} {name!r} is provided by both {owners[name]} and {impl.plugin_name}"
                    )
                merged[name], owners[name] = cls, impl.plugin_name
        return merged

    def create(self, kind: str, name: str, params: dict[str, Any], field: str) -> Any:
        """Instantiate plugin ``name`` with the scene's parameters, naming bad fields.

        A class that declares its parameters (``granflow.params.declare``) has them
        converted and checked by the declarations; any other is checked against its
        signature."""
        available = self.registry(kind)
        if name not in available:
            known = ", ".join(sorted(available)) or "none"
            raise SceneError(field, name, f"unknown {kind.replace('_', ' ')} (known: {known})")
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


@cache
def default_manager() -> PluginManager:
    """The process-wide manager with every installed plugin loaded."""
    return PluginManager()


def register_plugin(plugin: object, name: str | None = None) -> None:
    """Register a plugin (module or object with hookimpls) with the default manager."""
    default_manager().register(plugin, name=name)
