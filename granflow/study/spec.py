"""Study specs: a ``[sweep]`` table read and checked in one place, before anything runs.

A spec names a scene, the seeds of an ensemble, a grid of dotted scene keys (the runs are
the product of all lists, once per seed) and optional labelled variants, each a set of
dotted overrides (``[sweep.variants.model.hooke]``), for choices that change several keys at
once. Every error names the field and the value.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import SceneError, require
from ..inputs import existing_file
from ..scene import parse_toml, read_toml_file

SPEC_KEYS = {
    "name": "a label for the study (default: the file's name)",
    "description": "one line saying what the study asks",
    "scene": "a built-in scene name or a TOML path (relative to the spec file)",
    "steps": "steps per run (default: the scene's own)",
    "seconds": "simulated time per run instead of steps: steps = seconds / dt",
    "seeds": "the ensemble: every grid point runs once per seed",
    "record": "true (every recorder, as granflow run), false, or a list of recorders",
    "analyze": "analyse each record; its scalars join the table",
    "remaining_at": "steps at which the particles left are counted",
    "set": "dotted scene keys -> one value each, set in every run (before the grid)",
    "unset": "dotted scene keys or tables removed from every run (before the grid)",
    "grid": "dotted scene keys -> lists of values",
    "variants": "NAME -> LABEL -> dotted overrides, one column NAME holding the label",
}
RESERVED = {"scene.seed": "use sweep.seeds", "scene.steps": "use sweep.steps"}


@dataclass(frozen=True)
class Spec:
    """A checked study: what to run, before the runs are expanded."""

    name: str
    scene: str
    seeds: tuple[int | None, ...]  # (None,): one run per grid point with the scene's own seed
    grid: dict[str, list[Any]] = field(default_factory=dict)
    variants: dict[str, dict[str, dict[str, Any]]] = field(default_factory=dict)
    steps: int | None = None
    seconds: float | None = None
    record: bool | tuple[str, ...] = False
    analyze: bool = False
    remaining_at: tuple[int, ...] = ()
    description: str = ""
    fixed: dict[str, Any] = field(default_factory=dict)  # ``set``: every run's overrides
    unset: tuple[str, ...] = ()

    @property
    def columns(self) -> list[str]:
        """The table's grid columns: the grid keys, then the variant names."""
        return [*self.grid, *self.variants]


def builtin_study_names() -> list[str]:
    """Names of the studies shipped with granflow."""
    folder = resources.files("granflow.study") / "specs"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_study_text(name: str) -> str:
    """The TOML text of a built-in study."""
    return (resources.files("granflow.study") / "specs" / f"{name}.toml").read_text("utf-8")


def load_spec(source: str | Path | dict[str, Any] | Spec) -> Spec:
    """A spec from a built-in name, a TOML path or a dict holding a ``sweep`` table."""
    if isinstance(source, Spec):
        return source
    if isinstance(source, dict):
        return parse_spec(source, "sweep", None)
    path = Path(source)
    if str(source) in builtin_study_names():
        text = builtin_study_text(str(source))
        return parse_spec(parse_toml(text, str(source)), str(source), None)
    if not path.exists():
        known = ", ".join(builtin_study_names())
        raise SceneError("spec", str(source), f"no such file or built-in study ({known})")
    return parse_spec(read_toml_file(existing_file(path, "spec")), path.stem, path.parent)


def parse_spec(data: dict[str, Any], default_name: str, base: Path | None) -> Spec:
    """Check a parsed spec file; a scene path is taken relative to ``base``."""
    for key, value in data.items():
        require(key == "sweep", key, value, "unknown table (a spec holds only [sweep])")
    table = data.get("sweep")
    require(isinstance(table, dict), "sweep", table, "missing table")
    for key, value in table.items():
        known = ", ".join(SPEC_KEYS)
        require(key in SPEC_KEYS, f"sweep.{key}", value, f"unknown key (known: {known})")
    scene = table.get("scene")
    require(isinstance(scene, str) and scene != "", "sweep.scene", scene, "must be a name or path")
    if base is not None and scene.endswith(".toml") and not Path(scene).is_absolute():
        scene = str(base / scene)
    record = _recorders(table.get("record", False))
    analyze = table.get("analyze", False)
    require(isinstance(analyze, bool), "sweep.analyze", analyze, "must be true or false")
    require(
        not analyze or record is True or "mcap" in (record or ()),
        "sweep.analyze",
        analyze,
        "needs the MCAP record (record = true or record = ['mcap'])",
    )
    steps, seconds = table.get("steps"), table.get("seconds")
    require(steps is None or seconds is None, "sweep.seconds", seconds, "give steps or seconds")
    if steps is not None:
        require(_integer(steps) and steps > 0, "sweep.steps", steps, "must be a whole number > 0")
    if seconds is not None:
        ok = isinstance(seconds, int | float) and not isinstance(seconds, bool) and seconds > 0
        require(ok, "sweep.seconds", seconds, "must be a number > 0")
    name = table.get("name", default_name)
    plain = isinstance(name, str) and name not in ("", ".", "..") and "/" not in name
    require(plain, "sweep.name", name, "must be a plain name (it names the study's folder)")
    return Spec(
        name=name,
        scene=scene,
        seeds=_seeds(table.get("seeds", [None])),
        grid=_grid(table.get("grid", {})),
        variants=_variants(table.get("variants", {}), table.get("grid", {})),
        steps=steps,
        seconds=None if seconds is None else float(seconds),
        record=record,
        analyze=analyze,
        remaining_at=_steps_list(table.get("remaining_at", [])),
        description=str(table.get("description", "")),
        fixed=_fixed(table.get("set", {})),
        unset=_unset(table.get("unset", [])),
    )


def _fixed(value: Any) -> dict[str, Any]:
    require(isinstance(value, dict), "sweep.set", value, "must be a table of dotted keys")
    for key, item in value.items():
        field_name = f"sweep.set.{key}"
        require(key.count(".") >= 1, field_name, item, "must be a dotted scene key")
        require(key not in RESERVED, field_name, item, RESERVED.get(key, ""))
    return copy.deepcopy(value)


def _unset(value: Any) -> tuple[str, ...]:
    ok = isinstance(value, list) and all(isinstance(k, str) and k for k in value)
    require(ok, "sweep.unset", value, "must be a list of dotted scene keys")
    return tuple(value)


def _integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _recorders(value: Any) -> bool | tuple[str, ...]:
    """``true`` (every recorder the plugins provide, as ``granflow run``), ``false``, or
    recorders by name (checked against the plugins when the runs are planned)."""
    if isinstance(value, bool):
        return value
    ok = isinstance(value, list) and all(isinstance(v, str) for v in value)
    require(ok, "sweep.record", value, "must be true, false or a list of recorder names")
    return tuple(dict.fromkeys(value))


def _seeds(value: Any) -> tuple[int | None, ...]:
    if value == [None]:  # no ensemble: the scene's own seed
        return (None,)
    ok = isinstance(value, list) and value and all(_integer(s) and s >= 0 for s in value)
    require(bool(ok), "sweep.seeds", value, "must be a non-empty list of whole numbers >= 0")
    require(len(set(value)) == len(value), "sweep.seeds", value, "has a seed twice")
    return tuple(value)


def _steps_list(value: Any) -> tuple[int, ...]:
    ok = isinstance(value, list) and all(_integer(s) and s > 0 for s in value)
    require(ok, "sweep.remaining_at", value, "must be a list of whole numbers > 0")
    return tuple(sorted(set(value)))


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _grid(value: Any) -> dict[str, list[Any]]:
    require(isinstance(value, dict), "sweep.grid", value, "must be a table")
    grid = {}
    for key, values in value.items():
        field_name = f"sweep.grid.{key}"
        require(
            isinstance(values, list),
            field_name,
            values,
            'must be a list of values (quote dotted keys: "hopper.outlet" = [...])',
        )
        require(len(values) > 0, field_name, values, "must not be empty")
        require(key.count(".") >= 1, field_name, values, "must be a dotted scene key")
        require(key not in RESERVED, field_name, values, RESERVED.get(key, ""))
        canon = [_canonical(v) for v in values]
        require(len(set(canon)) == len(canon), field_name, values, "has a value twice")
        grid[key] = copy.deepcopy(values)
    return grid


def _variants(value: Any, grid: dict[str, Any]) -> dict[str, dict[str, dict[str, Any]]]:
    require(isinstance(value, dict), "sweep.variants", value, "must be a table")
    variants: dict[str, dict[str, dict[str, Any]]] = {}
    for name, labels in value.items():
        field_name = f"sweep.variants.{name}"
        require(name not in grid, field_name, labels, "is also a grid key")
        ok = isinstance(labels, dict) and labels
        require(bool(ok), field_name, labels, "must be a table LABEL -> {dotted key = value}")
        for label, overrides in labels.items():
            require(
                isinstance(overrides, dict),
                f"{field_name}.{label}",
                overrides,
                "must be a table of dotted keys",
            )
            for key in overrides:
                where = f"{field_name}.{label}.{key}"
                require(key not in RESERVED, where, key, RESERVED.get(key, ""))
        variants[name] = copy.deepcopy(labels)
    return variants
