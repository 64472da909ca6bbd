"""An earlier ``results.json`` as the parts a reproduce of some ensembles keeps: the other
ensembles' runs, as they were analysed, and the other studies' claim numbers, so that
``reproduce --only X`` updates X's rows and keeps every other finished row."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..errors import SceneError
from .runs import ENSEMBLES, STUDIES, Reproduction, RunResult


def earlier_results(path: Path, mode: str) -> dict[str, Any] | None:
    """The content of the ``results.json`` at ``path`` if it was written in ``mode`` (a
    quick one is never merged into a full one, nor the reverse); None if there is none."""
    if not Path(path).is_file():
        return None
    try:
        content: dict[str, Any] = json.loads(Path(path).read_text("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SceneError("--out", str(path), f"cannot read the earlier results: {exc}") from None
    return content if content.get("mode") == mode else None


def _stored_result(label: str, entry: dict[str, Any], folder: Path) -> RunResult:
    """An ensemble's RunResult from its part of ``results.json``: each seed finished where it
    has an analysis; no arrays (its figures stay as they were drawn)."""
    by_label = {e.label: e for e in ENSEMBLES}
    runs = [
        {
            "seed": seed["seed"],
            "key": f"{label}-seed{seed['seed']}",
            "status": "ok" if seed.get("analysis") is not None else "failed",
            "summary": seed.get("summary") or {},
        }
        | ({"analysis": seed["analysis"]} if seed.get("analysis") is not None else {})
        for seed in entry.get("seeds", [])
    ]
    return RunResult(by_label[label], runs, folder, entry.get("analysis") or {})


def merged(
    done: Reproduction, earlier: dict[str, Any], folder: Path
) -> tuple[Reproduction, dict[str, Any]]:
    """``done`` with the ensembles of ``earlier`` that it did not run (known labels only),
    and the claim numbers of the studies it did not run."""
    ensembles = {}
    for e in ENSEMBLES:  # in the order a full reproduce writes them
        if e.label in done.ensembles:
            ensembles[e.label] = done.ensembles[e.label]
        elif isinstance(earlier.get(e.label), dict):
            ensembles[e.label] = _stored_result(e.label, earlier[e.label], folder)
    claims = earlier.get("claims", {})
    studies = {s: claims[s] for s in STUDIES if s not in done.studies and s in claims}
    return Reproduction(ensembles, dict(done.studies)), studies
