"""A scene as text: TOML files read as UTF-8, ``KEY=VALUE`` overrides, and dotted keys set
or removed in a plain dict before it is validated (``granflow.scene``)."""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path
from typing import Any

from .errors import SceneError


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


def to_toml(data: dict[str, Any]) -> str:
    """A scene's plain tables as TOML text that ``parse_toml`` reads back as ``data``: tables
    of tables as ``[a.b]`` headers, lists (of tables too) inline."""
    lines: list[str] = []

    def table(path: list[str], node: dict[str, Any]) -> None:
        values = {k: v for k, v in node.items() if not isinstance(v, dict)}
        if path and (values or not node):
            lines.extend(["", f"[{'.'.join(_key(p) for p in path)}]"])
        lines.extend(f"{_key(k)} = {_value(v)}" for k, v in values.items())
        for k, v in node.items():
            if isinstance(v, dict):
                table([*path, k], v)

    table([], data)
    return "\n".join(lines).lstrip("\n") + "\n"


def _key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)  # nan, inf, -inf
    if isinstance(value, int | str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML for {value!r}")
