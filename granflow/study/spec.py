"""Study specs: a ``[sweep]`` table read and checked in one place, before anything runs.

A spec names a scene, the seeds of an ensemble, a grid of dotted scene keys (the runs are
the product of all lists, once per seed) and optional labelled variants, each a set of
dotted overrides (``[sweep.variants.model.hooke]``), for choices that change several keys at
once. Every error names the field and the value.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import SceneError, require
from ..inputs import existing_file
from ..params import (
    ABSENT,
    Converter,
    Invalid,
    Param,
    array_of,
    boolean,
    convert_table,
    integer,
    positive_real,
    text,
)
from ..scene_text import parse_toml, read_toml_file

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


class _PlainName(Converter):
    """A name that makes one folder: not empty, no ``/``, not ``.`` or ``..``."""

    description = "a plain name (it names the study's folder)"

    def __call__(self, value: Any) -> str:
        if not isinstance(value, str) or value in ("", ".", "..") or "/" in value:
            raise ValueError(f"must be {self.description}")
        return value


class _Recorders(Converter):
    """``true`` (every recorder the plugins provide, as ``granflow run``), ``false``, or
    recorders by name (checked against the plugins when the runs are planned)."""

    description = "true, false or a list of recorder names"

    def __call__(self, value: Any) -> bool | tuple[str, ...]:
        if isinstance(value, bool):
            return value
        if isinstance(value, list | tuple) and all(isinstance(v, str) and v for v in value):
            return tuple(dict.fromkeys(value))
        raise ValueError(f"must be {self.description}")


class _Anything(Converter):
    """Any value, as given: a scene key's value, checked when the scene is resolved."""

    description = "a scene value"


@dataclass(frozen=True)
class _Distinct(Converter):
    """A list whose entries are all different (compared as canonical JSON)."""

    inner: Converter

    @property
    def description(self) -> str:  # a property, as the inner converter's is
        return f"{self.inner}, each different"

    def __call__(self, value: Any) -> list[Any]:
        items: list[Any] = self.inner(value)
        canon = [_canonical(v) for v in items]
        if len(set(canon)) != len(canon):
            raise ValueError("has a value twice")
        return items


@dataclass(frozen=True)
class _SceneKeys(Converter):
    """A table of dotted scene keys (or, with ``tables``, whole tables such as ``forces``),
    each value converted by ``item``; ``scene.seed`` and ``scene.steps`` belong to the spec's
    own keys."""

    item: Converter
    quote_hint: str = ""
    tables: bool = False

    @property
    def description(self) -> str:
        return f"a table of dotted scene keys -> {self.item}"

    def __call__(self, value: Any) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise ValueError(f"must be {self.description}")
        out = {}
        for key, item in value.items():
            where = f".{key}"
            if key.count(".") < 1 and not self.tables:
                raise Invalid(where, item, "must be a dotted scene key")
            if key in RESERVED:
                raise Invalid(where, item, RESERVED[key])
            try:
                out[key] = self.item(item)
            except Invalid as exc:
                raise exc.inside(where) from None
            except ValueError as exc:
                raise Invalid(where, item, f"{exc}{self.quote_hint}") from None
        return out


@dataclass(frozen=True)
class _Variants(Converter):
    """NAME -> LABEL -> dotted overrides: labelled choices, one column per NAME."""

    description = "a table NAME -> LABEL -> {dotted key = value}"

    def __call__(self, value: Any) -> dict[str, dict[str, dict[str, Any]]]:
        if not isinstance(value, dict):
            raise ValueError(f"must be {self.description}")
        overrides = _SceneKeys(_Anything(), tables=True)  # a value may replace a table
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for name, labels in value.items():
            if not isinstance(labels, dict) or not labels:
                raise Invalid(f".{name}", labels, "must be a table LABEL -> {dotted key = value}")
            out[name] = {}
            for label, table in labels.items():
                try:
                    out[name][label] = overrides(table)
                except Invalid as exc:
                    raise exc.inside(f".{name}.{label}") from None
                except ValueError as exc:
                    raise Invalid(f".{name}.{label}", table, str(exc)) from None
        return out


# Every key of [sweep], declared once: what it takes, what it means, its default.
SPEC: dict[str, Param] = {
    "name": Param(_PlainName(), "a label for the study (default: the file's name)", default=ABSENT),
    "description": Param(text, "one line saying what the study asks", default=ABSENT),
    "scene": Param(text, "a built-in scene name or a TOML path (relative to the spec file)"),
    "steps": Param(integer(low=1), "steps per run (default: the scene's own)", default=ABSENT),
    "seconds": Param(
        positive_real,
        "simulated time per run instead of steps: steps = seconds / dt",
        "s",
        default=ABSENT,
    ),
    "seeds": Param(
        _Distinct(array_of(integer(low=0), min_length=1)),
        "the ensemble: every grid point runs once per seed (default: the scene's own seed)",
        default=ABSENT,
    ),
    "record": Param(
        _Recorders(), "true (every recorder), false, or recorders by name", default=False
    ),
    "analyze": Param(boolean, "analyse each record; its scalars join the table", default=False),
    "remaining_at": Param(
        array_of(integer(low=1)), "steps at which the particles left are counted", default=ABSENT
    ),
    "set": Param(
        _SceneKeys(_Anything()),
        "dotted scene keys -> one value each, set in every run (before the grid)",
        default=ABSENT,
    ),
    "unset": Param(
        array_of(text), "dotted scene keys or tables removed from every run", default=ABSENT
    ),
    "grid": Param(
        _SceneKeys(
            _Distinct(array_of(_Anything(), min_length=1)),
            ' (quote dotted keys: "hopper.outlet" = [...])',
        ),
        "dotted scene keys -> lists of values; the runs are the product of all lists",
        default=ABSENT,
    ),
    "variants": Param(
        _Variants(),
        "NAME -> LABEL -> dotted overrides, one column NAME holding the label",
        default=ABSENT,
    ),
}


def parse_spec(data: dict[str, Any], default_name: str, base: Path | None) -> Spec:
    """Check a parsed spec file by the declarations of ``SPEC``; a scene path is taken
    relative to ``base``."""
    for key, value in data.items():
        require(key == "sweep", key, value, "unknown table (a spec holds only [sweep])")
    table = data.get("sweep")
    if not isinstance(table, dict):
        raise SceneError("sweep", table, "missing table")
    got = convert_table(table, SPEC, "sweep")
    scene = got["scene"]
    if base is not None and scene.endswith(".toml") and not Path(scene).is_absolute():
        scene = str(base / scene)
    record, analyze = got["record"], got["analyze"]
    require(
        not analyze or record is True or "mcap" in (record or ()),
        "sweep.analyze",
        analyze,
        "needs the MCAP record (record = true or record = ['mcap'])",
    )
    steps, seconds = got.get("steps"), got.get("seconds")
    require(steps is None or seconds is None, "sweep.seconds", seconds, "give steps or seconds")
    grid = got.get("grid", {})
    variants = got.get("variants", {})
    for name, labels in variants.items():
        require(name not in grid, f"sweep.variants.{name}", labels, "is also a grid key")
    return Spec(
        name=got.get("name", default_name),
        scene=scene,
        seeds=tuple(got.get("seeds", [None])),
        grid=grid,
        variants=variants,
        steps=steps,
        seconds=seconds,
        record=record,
        analyze=analyze,
        remaining_at=tuple(sorted(set(got.get("remaining_at", [])))),
        description=got.get("description", ""),
        fixed=got.get("set", {}),
        unset=tuple(got.get("unset", [])),
    )


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))
