"""A spec expanded into runs: every grid point and seed as a resolved scene (plain data),
named by a content hash, each scene checked (core fields and plugin parameters) up front."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from typing import Any

from .. import __version__
from ..errors import SceneError
from ..plugins import KINDS, PluginManager, default_manager
from ..scene import Scene
from ..scene_keys import CORE
from ..scene_text import apply_override
from .spec import Spec


def canonical_json(value: Any) -> str:
    """JSON with sorted keys and no spaces: equal data, equal text."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_key(scene: dict[str, Any], steps: int, extra: dict[str, Any] | None = None) -> str:
    """The name of a run: sha256 of its resolved scene, steps and granflow's version."""
    content = {"scene": scene, "steps": steps, "version": __version__, **(extra or {})}
    return hashlib.sha256(canonical_json(content).encode()).hexdigest()[:32]


def _column_value(value: Any) -> Any:
    """A grid value as a table cell: scalars as they are, tables and lists as JSON."""
    return value if isinstance(value, bool | int | float | str) else canonical_json(value)


def _points(spec: Spec) -> list[tuple[dict[str, Any], list[tuple[str, str, Any]]]]:
    """(cells, overrides) per grid point; an override is (field for errors, key, value)."""
    axes: list[list[tuple[Any, list[tuple[str, str, Any]]]]] = []
    for key, values in spec.grid.items():
        axes.append([(v, [(f"sweep.grid.{key}", key, v)]) for v in values])
    for name, labels in spec.variants.items():
        field = f"sweep.variants.{name}"
        axes.append(
            [
                (label, [(f"{field}.{label}.{k}", k, v) for k, v in overrides.items()])
                for label, overrides in labels.items()
            ]
        )
    points = []
    for combo in itertools.product(*axes):
        cells = {col: _column_value(v) for col, (v, _) in zip(spec.columns, combo, strict=True)}
        # variants first, so that a grid key refines what a variant set
        layers = [*combo[len(spec.grid) :], *combo[: len(spec.grid)]]
        points.append((cells, [o for _, overrides in layers for o in overrides]))
    return points


def _resolved(base: dict[str, Any], overrides: list[tuple[str, str, Any]], seed: Any) -> Scene:
    data = copy.deepcopy(base)
    for field, key, value in overrides:
        try:
            apply_override(data, key, copy.deepcopy(value))
        except SceneError as exc:
            raise SceneError(field, exc.value, exc.reason) from None
    if seed is not None:
        apply_override(data, "scene.seed", seed)
    try:
        return Scene(data)
    except SceneError as exc:
        raise SceneError(_named(exc.field, overrides), exc.value, exc.reason) from None


def _named(field: str, overrides: list[tuple[str, str, Any]]) -> str:
    """A scene field as the spec names it, when a grid key or variant set it."""
    for spec_field, key, _ in overrides:
        if field == key or key.startswith(field + "."):
            return spec_field
        if field.startswith(key + "."):
            return f"{spec_field}{field[len(key) :]}"
    return field


def plugin_tables(scene: Scene) -> list[tuple[str, str, dict[str, Any], str]]:
    """(kind, name, parameters, field) of every plugin ``scene`` names, kind by kind
    (``granflow.plugins.KINDS``), in the scene's order within a kind."""
    tables = []
    for kind, spec in KINDS.items():
        if spec.section is None:
            continue
        table = scene.table(spec.section)
        if spec.key is None:
            tables += [(kind, n, dict(p), f"{spec.section}.{n}") for n, p in table.items()]
        else:
            params = {k: v for k, v in table.items() if k not in CORE[spec.section]}
            tables.append((kind, table[spec.key], params, spec.section))
    return tables


def check_plugins(scene: Scene, plugins: PluginManager, seen: set[str]) -> None:
    """Construct every plugin a scene names (cheap: nothing is built), so that an unknown
    plugin or parameter is refused before any run starts."""
    for kind, name, params, field in plugin_tables(scene):
        token = canonical_json([kind, name, params])
        if token not in seen:
            plugins.create(kind, name, params, field)
            seen.add(token)


def _recorders(spec: Spec, plugins: PluginManager) -> list[str]:
    """The recorders each run adds: with ``record = true`` every one the plugins provide
    and can import (as ``granflow run`` does), else those named, which must exist."""
    registry = plugins.registry("recorder")
    if spec.record is True:
        return list(registry.loadable())
    for name in spec.record or ():
        if name not in registry:
            known = ", ".join(registry) or "none"
            raise SceneError("sweep.record", name, f"unknown recorder (known: {known})")
    return list(spec.record or ())


def plan(spec: Spec, plugins: PluginManager | None = None) -> list[dict[str, Any]]:
    """Every run of ``spec`` as plain data (key, seed, cells, the resolved scene with its
    recorders, steps, analyze, remaining_at), in grid order with the seeds innermost;
    raises SceneError on the first bad point, before anything has run."""
    plugins = plugins or default_manager()
    try:
        base = Scene.load(spec.scene, unset=list(spec.unset)).to_dict()
    except SceneError as exc:
        names = {"--unset": "sweep.unset", "scene": "sweep.scene"}
        raise SceneError(names.get(exc.field, exc.field), exc.value, exc.reason) from None
    fixed = [(f"sweep.set.{key}", key, value) for key, value in spec.fixed.items()]
    recorders = _recorders(spec, plugins)
    seen: set[str] = set()
    tasks = []
    for cells, overrides in _points(spec):
        for seed in spec.seeds:
            scene = _resolved(base, fixed + overrides, seed)
            absent = [r for r in recorders if r not in scene.table("observers")]
            tables: dict[str, dict[str, Any]] = {f"observers.{r}": {} for r in absent}
            recorded = scene.with_overrides(**tables) if tables else scene
            try:
                check_plugins(recorded, plugins, seen)
            except SceneError as exc:
                named = _named(exc.field, fixed + overrides)
                raise SceneError(named, exc.value, exc.reason) from None
            steps = spec.steps or scene.steps
            if spec.seconds is not None:
                steps = max(1, round(spec.seconds / scene.dt))
            late = [s for s in spec.remaining_at if s > steps]
            if late:
                raise SceneError("sweep.remaining_at", late, f"past the run's {steps} steps")
            extra = {"remaining_at": list(spec.remaining_at)} if spec.remaining_at else None
            tasks.append(
                {
                    "key": run_key(recorded.data, steps, extra),
                    "seed": scene.seed,
                    "cells": cells,
                    "scene": recorded.data,
                    "steps": steps,
                    "analyze": spec.analyze,
                    "remaining_at": list(spec.remaining_at),
                }
            )
    return tasks
