"""The README's Results table, written from ``results.json`` between two marker lines, so
that the table a reader sees is the one the last full reproduce measured."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..errors import SceneError
from ..io import atomic_write

BEGIN = (
    "<!-- results table: written by granflow reproduce --readme from docs/results/results.json -->"
)
END = "<!-- end of the results table -->"


def table_markdown(rows: list[dict[str, str]]) -> str:
    """The claims as a Markdown table: claim, what the ensemble measured, verdict."""
    lines = [
        "| claim of the paper | granflow measured (mean ± seed standard error) | verdict |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {r['claim']} | {r['measured']} | {r['verdict']} |" for r in rows]
    return "\n".join(lines)


def rows_of(results: Path) -> list[dict[str, str]]:
    """The claim rows a ``results.json`` holds."""
    content: dict[str, Any] = json.loads(Path(results).read_text("utf-8"))
    return list(content.get("table", []))


def rows_in(text: str) -> list[dict[str, str]]:
    """The claim rows of the table between the markers of ``text``, read back (claim, what
    was measured, verdict): what ``table_markdown`` wrote."""
    start, end = block(text)
    lines = text[start:end].strip().splitlines()[2:]  # below the header and its rule
    cells = [line.removeprefix("| ").removesuffix(" |").split(" | ") for line in lines]
    return [dict(zip(("claim", "measured", "verdict"), row, strict=True)) for row in cells]


def block(text: str, field: str = "--readme") -> tuple[int, int]:
    """Where the table between the markers starts and ends in ``text``."""
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise SceneError(field, "README", f"has no lines {BEGIN!r} ... {END!r}")
    return start + len(BEGIN) + 1, end


def update_readme(readme: Path, rows: list[dict[str, str]]) -> None:
    """Replace the table between the markers of ``readme`` (refused if they are missing)."""
    text = Path(readme).read_text("utf-8")
    start, end = block(text)
    new = text[:start] + table_markdown(rows) + "\n" + text[end:]
    atomic_write(Path(readme), lambda handle: handle.write(new.encode()))
