"""Scenes: TOML files (or dicts) that say everything a run needs, validated up front.

A scene is nested tables: ``[scene]`` (name, seed, dt, steps, units, gravity), ``[hopper]``
or ``[[walls.segments]]``, ``[walls]`` (model and its parameters), ``[particles]``,
``[forces.NAME]``, ``[integrator]``, ``[neighbours]``, ``[sources.NAME]``, ``[controllers.NAME]``,
``[observers.NAME]``, ``[rotation]`` and ``[stability]``. Core fields are checked here; plugin
parameters are checked by the plugin manager against each plugin's signature. Every error
names the dotted field and the value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import SceneError, require
from .frozen import Frozen, freeze, thaw_table
from .inputs import existing_file
from .params import ABSENT, convert_table
from .plugins import PLUGIN_SECTIONS
from .scene_keys import AUTO, CORE, DEFAULT_SKIN, FILLED, MAX_SKIN, OPEN, UNIT_TOLERANCE
from .scene_text import apply_override, parse_override, parse_toml, read_toml_file, remove_key


def builtin_scene_names() -> list[str]:
    """Names of the scenes shipped with granflow."""
    folder = resources.files("granflow") / "scenes"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _builtin_text(name: str) -> str:
    return (resources.files("granflow") / "scenes" / f"{name}.toml").read_text("utf-8")


@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene, read-only: ``data`` holds every table (``Frozen``), the typed
    fields are the core's. A changed scene is a new one (``with_overrides``); ``to_dict``
    gives a plain copy to edit or send elsewhere."""

    data: dict[str, Any]
    name: str = field(init=False)
    seed: int = field(init=False)
    dt: float = field(init=False)
    steps: int = field(init=False)
    units: str = field(init=False)
    gravity: float = field(init=False)
    d0: float = field(init=False)

    def __post_init__(self) -> None:
        data = thaw_table(self.data)
        for section in FILLED:
            data.setdefault(section, {})
        _validate(data)
        sc, p = data["scene"], data["particles"]
        for name, value in (
            ("name", sc["name"]),
            ("seed", sc["seed"]),
            ("dt", sc["dt"]),
            ("steps", sc["steps"]),
            ("units", sc["units"]),
            ("gravity", sc["gravity"]),
            ("d0", p["diameter"]),
        ):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "data", freeze(data))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scene) and self.data == other.data

    # -- construction -------------------------------------------------------------------
    @classmethod
    def load(
        cls,
        name_or_path: str | Path,
        overrides: list[str] | None = None,
        unset: list[str] | None = None,
    ) -> Scene:
        """A built-in scene by name or a TOML file by path, with ``KEY=VALUE`` overrides and
        dotted keys (or tables) to remove."""
        path = Path(name_or_path)
        if str(name_or_path) in builtin_scene_names():
            data = parse_toml(_builtin_text(str(name_or_path)), f"scene {name_or_path}")
        elif path.suffix == ".toml" or path.exists():
            data = read_toml_file(existing_file(path, "scene"))
        else:
            known = ", ".join(builtin_scene_names())
            raise SceneError("scene", str(name_or_path), f"unknown scene (built-in: {known})")
        for assignment in overrides or []:
            apply_override(data, *parse_override(assignment))
        for key in unset or []:
            remove_key(data, key)
        return cls(data)

    def with_overrides(self, **dotted: Any) -> Scene:
        """A copy with ``{"hopper.theta": 10}``-style changes (use ``**{...}``); a table as
        the value replaces the table (``observers={}`` drops every observer)."""
        data = self.to_dict()
        for key, value in dotted.items():
            apply_override(data, key, value)
        return Scene(data)

    def without(self, *dotted: str) -> Scene:
        """A copy with these dotted keys or tables removed (each must exist)."""
        data = self.to_dict()
        for key in dotted:
            remove_key(data, key)
        return Scene(data)

    def to_dict(self) -> dict[str, Any]:
        """The scene's tables as a plain dict of dicts and lists, the caller's to change."""
        return thaw_table(self.data)

    # -- tables ---------------------------------------------------------------------------
    def table(self, name: str) -> dict[str, Any]:
        """A top-level table, read-only (empty if absent)."""
        table: dict[str, Any] = self.data.get(name, Frozen())
        return table


# -- validation ---------------------------------------------------------------------------
def _validate(data: dict[str, Any]) -> None:
    """Check and convert ``data`` (a plain copy) in place: every core key converted by its
    declaration, the defaults filled, and the checks that span keys."""
    known = [*CORE, *PLUGIN_SECTIONS]
    for section, table in data.items():
        require(section in known, section, table, f"unknown section (valid: {', '.join(known)})")
        require(isinstance(table, dict), section, table, "must be a table")
    for section, declared in CORE.items():
        if section not in data:
            continue
        table = data[section]
        core = {k: v for k, v in table.items() if k in declared or section not in OPEN}
        converted = convert_table(core, declared, section, fill=section in FILLED)
        data[section] = {**table, **converted}
    d0 = _validate_particles(data)
    _validate_hopper(data, d0)
    _validate_segments(data)
    if "rotation" in data:  # the inertia of the bodies the mass law weighs
        data["rotation"].setdefault("inertia", data["particles"]["mass_law"])
    neighbours = data["neighbours"]
    neighbours.setdefault("skin", DEFAULT_SKIN * d0)  # the skin scales with d0
    require(
        neighbours["skin"] == AUTO or neighbours["skin"] <= MAX_SKIN * d0,
        "neighbours.skin",
        neighbours["skin"],
        f"must be <= {MAX_SKIN:g} d0 (a wider skin lists nearly every pair)",
    )
    for section in PLUGIN_SECTIONS:
        for name, params in data.get(section, {}).items():
            require(isinstance(params, dict), f"{section}.{name}", params, "must be a table")


def _validate_particles(data: dict[str, Any]) -> float:
    """Fill the particle defaults and check explicit particles; returns d0."""
    p = data.setdefault("particles", {})
    defaults = {k: v.default for k, v in CORE["particles"].items() if v.default is not ABSENT}
    if "positions" in p:
        defaults.pop("count")
    data["particles"] = p = {**defaults, **p}
    if "positions" in p:
        n = len(p["positions"])
        require(n > 0, "particles.positions", [], "is empty: there is nothing to simulate")
        for key in ("velocities", "diameters"):
            if key in p:
                require(
                    len(p[key]) == n,
                    f"particles.{key}",
                    len(p[key]),
                    f"must have one entry per position ({n})",
                )
    require(
        "start_overlap" not in p or "positions" in p,
        "particles.start_overlap",
        p.get("start_overlap"),
        "applies to explicit positions only (random places never overlap; a lattice "
        "has its squeeze)",
    )
    if "region" in p:
        r = p["region"]
        require(r[0] < r[1] and r[2] < r[3], "particles.region", r, "must have x0 < x1 and y0 < y1")
    return float(p["diameter"])


def _validate_segments(data: dict[str, Any]) -> None:
    for k, seg in enumerate(data["walls"].get("segments", [])):
        require(seg["a"] != seg["b"], f"walls.segments[{k}]", seg, "a and b coincide")
        if "side" in seg:
            length = math.hypot(*seg["side"])
            require(
                abs(length - 1.0) <= UNIT_TOLERANCE,
                f"walls.segments[{k}].side",
                seg["side"],
                f"must be a unit vector (its length is {length:.6g})",
            )


def _validate_hopper(data: dict[str, Any], d0: float) -> None:
    h = data.get("hopper")
    if h is None:
        return
    require(
        h["outlet"] >= d0, "hopper.outlet", h["outlet"], f"narrower than a particle (d0 = {d0})"
    )
