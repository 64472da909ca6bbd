"""Fuzzing the files a user writes: scene and study TOML files with nested tables, arrays of
the wrong shape or type, NaN and infinities, text where numbers go, and bytes that are not
UTF-8 or cut the file short. Whatever the file holds, granflow answers with exit 0, 2 or 3
and lines of its own (one error line at most), and writes nothing on bad input."""

from __future__ import annotations

import contextlib
import io
import json
import math
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import granflow.study.engine
from granflow.cli import main

BASE_SCENE: dict[str, Any] = {
    "scene": {"name": "fuzz", "dt": 2e-4, "steps": 10, "seed": 1},
    "hopper": {"theta": 60.0, "outlet": 7.0, "height": 25.0},
    "walls": {"model": "particle_wall", "diameters": [0.4, 0.8]},
    "particles": {"count": 20, "width": 0.1},
    "forces": {"hertz": {"Y": 1e6}, "normal_dashpot": {"gamma": 500.0}},
    "sources": {"outlet": {"below": -1.0}},
}
SCENE_KEYS = [
    "scene.dt",
    "scene.steps",
    "scene.seed",
    "scene.name",
    "scene.units",
    "scene.gravity",
    "hopper",
    "hopper.theta",
    "hopper.outlet",
    "hopper.height",
    "particles",
    "particles.count",
    "particles.width",
    "particles.mass_law",
    "particles.positions",
    "particles.velocities",
    "particles.diameters",
    "particles.region",
    "particles.placement",
    "walls",
    "walls.model",
    "walls.diameters",
    "walls.friction",
    "walls.segments",
    "forces",
    "forces.hertz",
    "forces.hertz.Y",
    "forces.normal_dashpot.gamma",
    "forces.cundall.mu",
    "sources.outlet.below",
    "sources.refill.band",
    "observers.snapshots.at",
    "controllers.clogs.quiet",
    "integrator.name",
    "neighbours.skin",
    "stability.max_overlap",
    "stability.check_every",
    "numerics.dtype",
    "nonsense",
    "scene.nonsense",
]
BASE_SPEC: dict[str, Any] = {
    "sweep": {"scene": "small_hopper", "steps": 5, "seeds": [1], "grid": {"hopper.outlet": [7.0]}}
}
SPEC_KEYS = [
    "sweep.scene",
    "sweep.steps",
    "sweep.seconds",
    "sweep.seeds",
    "sweep.name",
    "sweep.record",
    "sweep.analyze",
    "sweep.remaining_at",
    "sweep.set",
    "sweep.unset",
    "sweep.grid",
    "sweep.grid.hopper.outlet",
    "sweep.grid.forces.cundall.mu",
    "sweep.variants",
    "sweep.variants.method",
    "sweep.nonsense",
    "sweep",
    "other",
]

SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 0, -1, 0.5, 1e-300, 1e300, 2**63])
SCALARS = st.one_of(
    st.integers(-(10**6), 10**6),
    st.floats(-1e6, 1e6, allow_nan=False),
    SPECIAL,
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from(["small_hopper", "line_wall", "velocity_verlet", "float32", "../x", ""]),
)
NEAR_MISSES = st.sampled_from(
    [
        [[0.0, 5.0], [1.0]],
        [[0.0, 5.0], [1.0, 5.0, 2.0]],
        [[0.0, math.nan]],
        [["0", "5"]],
        [{"a": [0.0, 0.0], "b": [1.0]}],
        [{"a": [0.0, 0.0], "b": [1.0, 0.0], "side": [0.0, 2.0]}],
        [{"a": [-9.0, 0.0], "b": [9.0, 0.0]}],
        [0.4, -0.8],
        [[1, 2], [3, 4]],
        {"Y": "stiff"},
        {"nested": {"deeper": [1, {"x": math.inf}]}},
        [],
        {},
    ]
)
XY = st.lists(st.floats(-20, 20), min_size=2, max_size=2)
PLAUSIBLE = st.one_of(  # values of the right kind, often in range: the runs that go ahead
    st.floats(0, 50),
    st.integers(0, 50),
    XY,
    st.lists(XY, min_size=1, max_size=3),
    st.lists(st.fixed_dictionaries({"a": XY, "b": XY}), min_size=1, max_size=2),
)
VALUES = st.one_of(
    PLAUSIBLE,
    PLAUSIBLE,
    NEAR_MISSES,
    st.recursive(
        SCALARS,
        lambda inner: st.one_of(
            st.lists(inner, max_size=4),
            st.dictionaries(st.sampled_from(["a", "b", "x", "Y", "at"]), inner, max_size=3),
        ),
        max_leaves=8,
    ),
)
DAMAGE = st.one_of(
    st.just(None),
    st.just(None),
    st.just(None),
    st.tuples(st.just("insert"), st.floats(0, 1), st.sampled_from([b"\xff", b"\xc3", b"\x00"])),
    st.tuples(st.just("cut"), st.floats(0, 1), st.just(b"")),
)


def toml_value(value: Any) -> str:
    """A value as TOML (inline tables for dicts; nan and inf as TOML spells them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value).replace("inf", "inf")
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_text(data: dict[str, Any]) -> str:
    """A document of tables: each top-level table a ``[header]``, anything else inline."""
    lines = []
    for section, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{json.dumps(section)}]")
            lines += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in table.items()]
        else:
            lines.insert(0, f"{json.dumps(section)} = {toml_value(table)}")
    return "\n".join(lines) + "\n"


def mutated(base: dict[str, Any], changes: list[tuple[str, Any]]) -> dict[str, Any]:
    """``base`` with each dotted key set to its value, tables made or replaced on the way."""
    data = json.loads(json.dumps(base))
    for key, value in changes:
        *parents, last = key.split(".")
        node = data
        for part in parents:
            if not isinstance(node.get(part), dict):
                node[part] = {}
            node = node[part]
        node[last] = value
    return data


def damaged(text: str, damage: tuple[str, float, bytes] | None) -> bytes:
    data = text.encode("utf-8")
    if damage is None:
        return data
    kind, where, extra = damage
    at = int(where * len(data))
    return data[:at] + extra + data[at:] if kind == "insert" else data[:at]


def answer(args: list[str]) -> tuple[int, list[str]]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(args)
    return code, err.getvalue().splitlines()


def check_one_line(code: int, lines: list[str], case: Any) -> None:
    event(f"exit {code}")
    assert code in (0, 2, 3), (case, lines)
    assert all(line.startswith("granflow: ") for line in lines), (case, lines)
    assert len([e for e in lines if e.startswith("granflow: error:")]) == (code != 0), (case, lines)


FUZZ = settings(
    max_examples=600,
    deadline=None,
    derandomize=True,  # the same cases on every run: CI stays reproducible
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@FUZZ
@given(
    changes=st.lists(st.tuples(st.sampled_from(SCENE_KEYS), VALUES), max_size=3),
    damage=DAMAGE,
)
def test_any_scene_file_is_answered_in_one_line(
    changes: list[tuple[str, Any]], damage: tuple[str, float, bytes] | None
) -> None:
    with tempfile.TemporaryDirectory() as root:
        path, out = Path(root) / "scene.toml", Path(root) / "run"
        path.write_bytes(damaged(toml_text(mutated(BASE_SCENE, changes)), damage))
        code, lines = answer(["run", str(path), "--out", str(out), "--no-record", "--steps", "5"])
        check_one_line(code, lines, (changes, damage))
        if code == 2:
            assert not out.exists(), (changes, damage, lines)


class _WouldRun(Exception):
    """Raised where a sweep would connect to its cluster: the spec was accepted."""


@FUZZ
@given(
    changes=st.lists(st.tuples(st.sampled_from(SPEC_KEYS), VALUES), max_size=3),
    damage=DAMAGE,
)
def test_any_study_file_is_answered_in_one_line(
    changes: list[tuple[str, Any]], damage: tuple[str, float, bytes] | None
) -> None:
    def refuse_to_connect(*args: Any, **kwargs: Any) -> None:
        raise _WouldRun

    with tempfile.TemporaryDirectory() as root, pytest.MonkeyPatch.context() as patch:
        patch.setattr(granflow.study.engine, "connect", refuse_to_connect)
        path, out = Path(root) / "study.toml", Path(root) / "sweep"
        path.write_bytes(damaged(toml_text(mutated(BASE_SPEC, changes)), damage))
        try:
            code, lines = answer(["sweep", str(path), "--out", str(out), "--quiet"])
        except _WouldRun:
            event("accepted")
            assert not out.exists(), (changes, damage)
            return
        check_one_line(code, lines, (changes, damage))
        if code == 2:
            assert not out.exists(), (changes, damage, lines)
