"""The force models ``granflow compare`` compares: a plugin's named model (``paper``,
``hooke``, ...: ``granflow_force_models``) or a TOML file with a ``[forces]`` table and
optionally ``[integrator]`` and ``[numerics]``, each checked as a scene is before anything
runs."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from ..errors import SceneError
from ..inputs import existing_file
from ..scene_text import read_toml_file

if TYPE_CHECKING:
    from ..interfaces import ForceLaw
    from ..plugins import PluginManager
    from ..scene import Scene

T = TypeVar("T")
HOOK = "granflow_force_models"
TABLES = ("forces", "integrator", "numerics")  # what a model file may hold


@dataclass(frozen=True)
class Model:
    """A force model: its name, its ``[forces]`` tables, the integrator table it fixes (or
    None: the integrators asked for) and its ``[numerics]``; ``source`` says where it came
    from (the plugin that names it, or its file)."""

    name: str
    forces: dict[str, dict[str, Any]]
    integrator: dict[str, Any] | None = None
    numerics: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def integrators(self, asked: list[str]) -> list[str]:
        """The integrators this model runs with: its own, if it names one, else ``asked``."""
        return [self.integrator["name"]] if self.integrator is not None else list(asked)

    def tables(self, integrator: str, dtype: str) -> dict[str, Any]:
        """The scene tables of this model with ``integrator`` in contact precision
        ``dtype``: ``forces``, ``integrator`` (with the model's parameters for its own) and
        ``numerics``."""
        own = self.integrator if self.integrator and self.integrator["name"] == integrator else {}
        return {
            "forces": copy.deepcopy(self.forces),
            "integrator": {**copy.deepcopy(own), "name": integrator},
            "numerics": {**copy.deepcopy(self.numerics), "dtype": dtype},
        }

    def force_laws(self, plugins: PluginManager) -> list[ForceLaw]:
        """The model's force laws as a scene builds them."""
        from ..build import create_force_laws

        return self._named(lambda: create_force_laws(self.scene("velocity_verlet"), plugins))

    def check(self, integrator: str, dtype: str, plugins: PluginManager) -> None:
        """Refuse what a scene of this model with ``integrator`` in precision ``dtype``
        could not build: a ``SceneError`` naming the model and the field."""
        from ..build import create_integrator

        scene = self._named(lambda: self.scene(integrator, dtype))
        self._named(lambda: create_integrator(scene, plugins))
        self.force_laws(plugins)

    def scene(self, integrator: str, dtype: str = "float64") -> Scene:
        """A one-disc scene with this model's tables, validated."""
        from ..scene import Scene

        data = {
            "scene": {"dt": 1e-4, "steps": 1, "gravity": 0.0},
            "particles": {"positions": [[0.0, 0.0]]},
            **self.tables(integrator, dtype),
        }
        return Scene(data)

    def _named(self, make: Callable[[], T]) -> T:
        """``make()``, a refusal naming this model before its field."""
        try:
            return make()
        except SceneError as exc:
            raise SceneError(f"{self.name}: {exc.field}", exc.value, exc.reason) from None


def builtin_models(plugins: PluginManager) -> dict[str, tuple[str, dict[str, Any]]]:
    """Every plugin's named models: ``{name: (plugin, tables)}``."""
    found: dict[str, tuple[str, dict[str, Any]]] = {}
    for owner, models in plugins.provided(HOOK):
        for name, tables in models.items():
            found.setdefault(str(name), (owner, tables))
    return found


def resolve(text: str, plugins: PluginManager) -> Model:
    """``text`` as a model: a plugin's named model, or a TOML model file; checked, with
    every refusal naming the field and the value."""
    named = builtin_models(plugins)
    if text in named:
        owner, tables = named[text]
        model = _from_tables(text, dict(tables), f"plugin {owner}")
    else:
        path = Path(text)
        if not path.exists() and path.suffix != ".toml":
            known = ", ".join(sorted(named))
            raise SceneError("MODEL", text, f"no such model or file (the named models: {known})")
        existing_file(path, "MODEL")
        model = _from_tables(path.stem, read_toml_file(path), str(path))
    model.force_laws(plugins)  # every law known, every parameter checked
    return model


def _from_tables(name: str, tables: dict[str, Any], source: str) -> Model:
    """A model from a file's (or a plugin's) tables: ``forces`` required and a table of
    tables, ``integrator`` naming one, nothing else."""
    for key in tables:
        if key not in TABLES:
            raise SceneError(f"{source}: {key}", tables[key], f"not a model table ({TABLES})")
    forces = tables.get("forces")
    if not isinstance(forces, dict) or not forces:
        raise SceneError(f"{source}: forces", forces, "a model needs a [forces] table of laws")
    for law, params in forces.items():
        if not isinstance(params, dict):
            raise SceneError(f"{source}: forces.{law}", params, "must be a table of parameters")
    integrator = tables.get("integrator")
    if integrator is not None and not (
        isinstance(integrator, dict) and isinstance(integrator.get("name"), str)
    ):
        raise SceneError(f"{source}: integrator", integrator, "must be a table with a name")
    numerics = tables.get("numerics", {})
    if not isinstance(numerics, dict):
        raise SceneError(f"{source}: numerics", numerics, "must be a table")
    if "dtype" in numerics:
        reason = "the precision is --dtype's (each given dtype is compared)"
        raise SceneError(f"{source}: numerics.dtype", numerics["dtype"], reason)
    return Model(name, copy.deepcopy(forces), copy.deepcopy(integrator), dict(numerics), source)
