"""What a resumed run may change: only keys whose declarations say they leave the physics
alone (``Param.physics``: a run's length, its threads, its name, or a plugin parameter
declared so), and any observer's parameters, since an observer only reads the run (the run
enforces it). Everything else would make the resumed run another run than the recorded one."""

from __future__ import annotations

from typing import Any

from .params import Param, parameters_of
from .plugins import KINDS, PluginManager
from .scene import Scene
from .scene_keys import CORE

READ_ONLY_SECTIONS = ("observers",)


def physics_changes(recorded: Scene, scene: Scene, plugins: PluginManager) -> list[str]:
    """The dotted keys in which ``scene`` differs from ``recorded`` and that change the
    physics, in order."""
    a, b = _flat(recorded.data), _flat(scene.data)
    differ = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    return [k for k in differ if changes_physics(k, scene, plugins)]


def changes_physics(key: str, scene: Scene, plugins: PluginManager) -> bool:
    """Whether the dotted ``key`` changes a run's physics, by its declaration; a key nothing
    declares (a plugin's undeclared parameter, a whole table) is taken to change it."""
    section, _, rest = key.partition(".")
    if section in READ_ONLY_SECTIONS:
        return False
    declared = CORE.get(section, {})
    if rest in declared:
        return declared[rest].physics
    param = _plugin_param(section, rest, scene, plugins)
    return True if param is None else param.physics


def _plugin_param(section: str, rest: str, scene: Scene, plugins: PluginManager) -> Param | None:
    """The declared parameter of a plugin that ``section.rest`` names, if any."""
    for kind, spec in KINDS.items():
        if spec.section != section:
            continue
        name: str | None
        if spec.key is None:  # [section.NAME] tables, one per plugin
            name, _, parameter = rest.partition(".")
        else:  # one [section] table whose key names the plugin
            name, parameter = scene.table(section).get(spec.key), rest
        registry = plugins.registry(kind)
        if name is None or name not in registry:
            return None
        return (parameters_of(registry[name]) or {}).get(parameter)
    return None


def _flat(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out
