"""Scenes: TOML files (or dicts) that say everything a run needs, validated up front.

A scene is nested tables: ``[scene]`` (name, seed, dt, steps, units, gravity), ``[hopper]``
or ``[[walls.segments]]``, ``[walls]`` (model and its parameters), ``[particles]``,
``[forces.NAME]``, ``[integrator]``, ``[neighbours]``, ``[sources.NAME]``,
``[observers.NAME]`` and ``[stability]``. Core fields are checked here; plugin parameters
are checked by the plugin manager against each plugin's signature. Every error names the
dotted field and the value.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .contacts import PRECISIONS
from .errors import SceneError, require
from .inputs import existing_file
from .params import (
    ABSENT,
    Param,
    array_of,
    convert_table,
    integer,
    non_negative_real,
    one_of,
    positive_real,
    real,
    real_in,
    table_of,
    text,
)

UNITS = {
    "paper": "lengths in d0, masses in the mass of a d0 particle, time in s (g = 10)",
    "si": "metres, kilograms, seconds; numbers are taken as given",
}

_XY = array_of(real, length=2)
_SEGMENT = table_of(
    a=Param(_XY, "one end", "length"),
    b=Param(_XY, "the other end", "length"),
    side=Param(_XY, "unit normal towards the flow (walls of discs sit behind it)", default=ABSENT),
    tag=Param(text, "a name for the segment", default=ABSENT),
)
UNIT_TOLERANCE = 1e-6  # |side| may differ from 1 by this much

# Every core key, declared once: its type and range, unit, description and default. A table
# the scene leaves out gets the defaults of the sections marked in FILLED; [hopper] and
# [particles] are checked where given. Plugin tables are declared by their plugins.
CORE: dict[str, dict[str, Param]] = {
    "scene": {
        "name": Param(text, "the run's name (its default output folder)", default="unnamed"),
        "description": Param(text, "one line for `granflow scenes`", default=ABSENT),
        "seed": Param(integer(low=0), "every random draw goes through this seed", default=0),
        "dt": Param(positive_real, "time step", "s"),
        "steps": Param(integer(low=1), "steps to run"),
        "units": Param(one_of(*UNITS), "how to read every number (a label)", default="paper"),
        "gravity": Param(non_negative_real, "magnitude, pointing -y", "length/s^2", default=10.0),
    },
    "hopper": {
        "theta": Param(
            real_in(0, 180, low_open=True, high_open=True),
            "full opening angle between the walls",
            "degrees",
        ),
        "outlet": Param(positive_real, "D: the gap between the walls' lower ends", "length"),
        "height": Param(positive_real, "height of the walls above the outlet", "length"),
    },
    "particles": {
        "count": Param(integer(low=0), "particles placed at random in the hopper", default=0),
        "diameter": Param(positive_real, "d0, the mean diameter", "length", default=1.0),
        "width": Param(real_in(0, 0.5), "relative width w of the Gaussian sizes", default=0.0),
        "mass": Param(positive_real, "mass of a d0 particle", "mass", default=1.0),
        "mass_law": Param(one_of("sphere", "disc"), "m ~ d^3 or d^2", default="sphere"),
        "region": Param(array_of(real, length=4), "[x0, x1, y0, y1] to place in", default=ABSENT),
        "placement": Param(
            one_of("random", "lattice"),
            "random (the default) or a dense triangular lattice at rest, lowest rows first",
            default=ABSENT,
        ),
        "squeeze": Param(
            non_negative_real,
            "lattice: overlap of adjacent rows at unit depth below the top, growing as "
            "depth^(2/3) (Hertz under the weight above), so a pile starts compressed",
            "length^(1/3)",
            default=ABSENT,
        ),
        "positions": Param(array_of(_XY), "explicit [x, y] per particle", "length", ABSENT),
        "velocities": Param(array_of(_XY), "[vx, vy] per position", "length/s", ABSENT),
        "diameters": Param(array_of(positive_real), "one per position", "length", ABSENT),
        "start_overlap": Param(
            real_in(0, 1),
            "positions: the largest overlap a pair may start with, a share of its mean "
            "diameter (default 1e-9: none; a pile started compressed on purpose raises it)",
            default=ABSENT,
        ),
    },
    "walls": {
        "model": Param(text, "wall model plugin", default="particle_wall"),
        "segments": Param(
            array_of(_SEGMENT), "straight walls: [[walls.segments]] a, b, side, tag", default=ABSENT
        ),
    },
    "integrator": {
        "name": Param(text, "integrator plugin", default="velocity_verlet"),
    },
    "neighbours": {
        "skin": Param(positive_real, "Verlet skin (default 0.2 d0)", "length", default=ABSENT),
        "sort_from": Param(
            integer(low=1),
            "particles from which each rebuild puts them in Z order (memory order)",
            default=ABSENT,
        ),
    },
    "numerics": {
        "dtype": Param(
            one_of(*PRECISIONS),
            "precision of the contact geometry, forces and history (positions stay double)",
            default=ABSENT,
        ),
        "threads": Param(
            integer(low=1),
            "threads that share the contact work of big groups (1: none; the bits are the same)",
            default=ABSENT,
        ),
        "thread_from": Param(
            integer(low=1),
            "contacts from which a group is worked in chunks by the threads",
            default=ABSENT,
        ),
    },
    "stability": {
        "max_overlap": Param(
            real_in(0, 1, low_open=True),
            "stop when an overlap passes this share of d",
            default=0.25,
        ),
        "check_every": Param(integer(low=1), "steps between stability checks", default=100),
        "preflight": Param(
            one_of("refuse", "warn", "off"), "what the pre-flight does", default="refuse"
        ),
    },
}
MAX_SKIN = 10.0  # in d0
FILLED = ("scene", "walls", "integrator", "neighbours", "stability")
# Tables whose other keys are a plugin's parameters, checked by the plugin.
OPEN = {"walls", "integrator"}
PLUGIN_SECTIONS = ("forces", "sources", "controllers", "observers")


def builtin_scene_names() -> list[str]:
    """Names of the scenes shipped with granflow."""
    folder = resources.files("granflow") / "scenes"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _builtin_text(name: str) -> str:
    return (resources.files("granflow") / "scenes" / f"{name}.toml").read_text("utf-8")


def read_toml_file(path: Path) -> dict[str, Any]:
    """A TOML file's tables. TOML is UTF-8 by definition, so the bytes are decoded as UTF-8
    whatever the locale; bytes that are not are refused with the line they are on."""
    data = Path(path).read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise SceneError(
            f"{path} line {line}",
            f"byte 0x{data[exc.start]:02x}",
            "not UTF-8 (a TOML file is UTF-8 text)",
        ) from None
    return parse_toml(text, str(path))


def parse_toml(text: str, source: str) -> dict[str, Any]:
    """TOML text to a dict; a syntax error becomes a SceneError naming the line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        lines = text.splitlines() or [""]
        found = re.search(r"at line (\d+)", str(exc))
        number = int(found.group(1)) if found else len(lines)
        line = lines[min(number, len(lines)) - 1].strip()
        raise SceneError(f"{source} line {number}", line, f"TOML syntax error: {exc}") from None


def parse_override(assignment: str) -> tuple[str, Any]:
    """``"hopper.theta=10"`` -> (``"hopper.theta"``, 10.0); the value is read as TOML and
    taken as a plain string when it is not valid TOML."""
    key, sep, raw = assignment.partition("=")
    key = key.strip()
    if not sep or not key:
        raise SceneError("--set", assignment, "expected KEY=VALUE")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def apply_override(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data[a][b][c] = value`` for the dotted key ``a.b.c``, making tables as needed."""
    parts = key.split(".")
    node = data
    for k, part in enumerate(parts[:-1]):
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise SceneError(".".join(parts[: k + 1]), child, "is not a table")
        node = child
    node[parts[-1]] = value


def remove_key(data: dict[str, Any], key: str) -> None:
    """Delete the dotted ``key`` (a value or a whole table); it must exist."""
    *parents, last = key.split(".")
    node: Any = data
    for part in parents:
        node = node.get(part) if isinstance(node, dict) else None
    if not isinstance(node, dict) or last not in node:
        raise SceneError("--unset", key, "no such key in the scene")
    del node[last]


@dataclass
class Scene:
    """A validated scene. ``data`` holds every table; the typed fields are the core's."""

    data: dict[str, Any]
    name: str = field(init=False)
    seed: int = field(init=False)
    dt: float = field(init=False)
    steps: int = field(init=False)
    units: str = field(init=False)
    gravity: float = field(init=False)
    d0: float = field(init=False)

    def __post_init__(self) -> None:
        self.data = copy.deepcopy(self.data)
        for section in FILLED:
            self.data.setdefault(section, {})
        self._validate()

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
        """A copy with ``{"hopper.theta": 10}``-style changes (use ``**{...}``)."""
        data = copy.deepcopy(self.data)
        for key, value in dotted.items():
            apply_override(data, key, value)
        return Scene(data)

    # -- tables ---------------------------------------------------------------------------
    def table(self, name: str) -> dict[str, Any]:
        """A top-level table (empty if absent)."""
        return self.data.get(name, {})

    # -- validation ---------------------------------------------------------------------
    def _validate(self) -> None:
        known = [*CORE, *PLUGIN_SECTIONS]
        for section, table in self.data.items():
            require(
                section in known, section, table, f"unknown section (valid: {', '.join(known)})"
            )
            require(isinstance(table, dict), section, table, "must be a table")
        for section, declared in CORE.items():
            if section not in self.data:
                continue
            table = self.data[section]
            core = {k: v for k, v in table.items() if k in declared or section not in OPEN}
            converted = convert_table(core, declared, section, fill=section in FILLED)
            self.data[section] = {**table, **converted}
        sc = self.data["scene"]
        self.name, self.seed, self.dt = sc["name"], sc["seed"], sc["dt"]
        self.steps, self.units, self.gravity = sc["steps"], sc["units"], sc["gravity"]
        self._validate_particles()
        self._validate_hopper()
        self._validate_segments()
        neighbours = self.data["neighbours"]
        neighbours.setdefault("skin", 0.2 * self.d0)  # the skin scales with d0
        require(
            neighbours["skin"] <= MAX_SKIN * self.d0,
            "neighbours.skin",
            neighbours["skin"],
            f"must be <= {MAX_SKIN:g} d0 (a wider skin lists nearly every pair)",
        )
        for section in PLUGIN_SECTIONS:
            for name, params in self.table(section).items():
                require(isinstance(params, dict), f"{section}.{name}", params, "must be a table")

    def _validate_particles(self) -> None:
        p = self.data.setdefault("particles", {})
        defaults = {k: v.default for k, v in CORE["particles"].items() if v.default is not ABSENT}
        if "positions" in p:
            defaults.pop("count")
        self.data["particles"] = p = {**defaults, **p}
        self.d0 = p["diameter"]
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
            require(
                r[0] < r[1] and r[2] < r[3], "particles.region", r, "must have x0 < x1 and y0 < y1"
            )

    def _validate_segments(self) -> None:
        for k, seg in enumerate(self.data["walls"].get("segments", [])):
            require(seg["a"] != seg["b"], f"walls.segments[{k}]", seg, "a and b coincide")
            if "side" in seg:
                length = math.hypot(*seg["side"])
                require(
                    abs(length - 1.0) <= UNIT_TOLERANCE,
                    f"walls.segments[{k}].side",
                    seg["side"],
                    f"must be a unit vector (its length is {length:.6g})",
                )

    def _validate_hopper(self) -> None:
        h = self.data.get("hopper")
        if h is None:
            return
        require(
            h["outlet"] >= self.d0,
            "hopper.outlet",
            h["outlet"],
            f"narrower than a particle (d0 = {self.d0})",
        )
