"""Scenes: TOML files (or dicts) that say everything a run needs, validated up front.

A scene is nested tables: ``[scene]`` (name, seed, dt, steps, units, gravity), ``[hopper]``
or ``[[walls.segments]]``, ``[walls]`` (model and its parameters), ``[particles]``,
``[forces.NAME]``, ``[integrator]``, ``[neighbours]``, ``[sources.NAME]``,
``[observers.NAME]`` and ``[stability]``. Core fields are checked here; plugin parameters
are checked by the plugin manager against each plugin's signature. Every error names the
dotted field and the value.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, NoReturn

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
from .plugins import KINDS, PLUGIN_SECTIONS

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
        "name": Param(
            text, "the run's name (its default output folder)", default="unnamed", physics=False
        ),
        "description": Param(text, "one line for `granflow scenes`", default=ABSENT, physics=False),
        "seed": Param(integer(low=0), "every random draw goes through this seed", default=0),
        "dt": Param(positive_real, "time step", "s"),
        "steps": Param(integer(low=1), "steps to run", physics=False),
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
            physics=False,
        ),
        "thread_from": Param(
            integer(low=1),
            "contacts from which a group is worked in chunks by the threads",
            default=ABSENT,
            physics=False,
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
OPEN = {k.section for k in KINDS.values() if k.key is not None}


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


class Frozen(dict[str, Any]):
    """A dict that refuses every change: a validated scene's tables. It compares, iterates,
    serialises to JSON and pickles (as a plain dict) like any dict."""

    @staticmethod
    def _refuse() -> NoReturn:
        raise TypeError("a Scene is read-only: make a changed copy with Scene.with_overrides")

    def __setitem__(self, key: str, value: Any) -> None:
        self._refuse()

    def __delitem__(self, key: str) -> None:
        self._refuse()

    # mypy holds a dict subclass's |= to dict's |, which no refusal (nor typeshed's own
    # dict.__ior__) matches
    def __ior__(self, other: Any) -> NoReturn:  # type: ignore[misc]
        self._refuse()

    def clear(self) -> None:
        self._refuse()

    def pop(self, *args: Any) -> Any:
        self._refuse()

    def popitem(self) -> tuple[str, Any]:
        self._refuse()

    def setdefault(self, *args: Any) -> Any:
        self._refuse()

    def update(self, *args: Any, **kwargs: Any) -> None:
        self._refuse()

    def __reduce__(self) -> tuple[type, tuple[dict[str, Any]]]:
        return dict, (thaw_table(self),)

    def __deepcopy__(self, memo: dict[int, Any]) -> dict[str, Any]:
        return thaw_table(self)


def freeze(value: Any) -> Any:
    """``value`` with every dict made a ``Frozen`` and every list a tuple, all the way down."""
    if isinstance(value, dict):
        return Frozen({key: freeze(item) for key, item in value.items()})
    if isinstance(value, list | tuple):
        return tuple(freeze(item) for item in value)
    return value


def thaw(value: Any) -> Any:
    """A plain, changeable deep copy of ``value``: dicts and lists again."""
    if isinstance(value, dict):
        return thaw_table(value)
    if isinstance(value, list | tuple):
        return [thaw(item) for item in value]
    return value


def thaw_table(table: dict[str, Any]) -> dict[str, Any]:
    """``thaw`` of a table: a plain dict of plain values."""
    return {key: thaw(item) for key, item in table.items()}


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
    neighbours = data["neighbours"]
    neighbours.setdefault("skin", 0.2 * d0)  # the skin scales with d0
    require(
        neighbours["skin"] <= MAX_SKIN * d0,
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
