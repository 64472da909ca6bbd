"""A scene as text: TOML files read as UTF-8, ``KEY=VALUE`` overrides, and dotted keys set
or removed in a plain dict before it is validated (``granflow.scene``)."""

from __future__ import annotations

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
