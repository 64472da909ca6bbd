"""What a reproduce writes: ``results.md``, ``results.json`` and the comparison figures; and
an earlier ``results.json`` read back as the parts a reproduce of some ensembles keeps (the
other ensembles' runs as they were analysed, the other studies' claim numbers), so that
``reproduce --only X`` updates X's rows and keeps every other finished row."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..errors import SceneError
from ..io import write_json
from ..record.jsonable import jsonable
from .claims import claims
from .numbers import claim_numbers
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


def write_report(
    done: Reproduction, out_dir: Path, quick: bool = False, keep: bool = False
) -> list[Path]:
    """``results.md``, ``results.json`` and the comparison figures in ``out_dir``; both
    files say which mode (full or quick) produced them. With ``keep`` (a reproduce of some
    ensembles) the ensembles and studies of an earlier ``results.json`` of the same mode that
    ``done`` did not run are kept, and every row is written again from them and ``done``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    mode = "quick" if quick else "full"
    earlier = earlier_results(out_dir / "results.json", mode) if keep else None
    ran, kept = done, dict[str, Any]()
    if earlier is not None:
        done, kept = merged(done, earlier, out_dir)
    numbers = _update(kept, claim_numbers(done))
    rows = claims(done, numbers)
    lines = [
        f"Mode: **{mode}**"
        + (" (3,000 steps a run, 2 seeds: checks the pipeline, not the physics)" if quick else ""),
        "",
        "| claim | granflow measured (mean ± seed standard error) | verdict | runs | figure |",
        "| --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['claim']} | {r['measured']} | {r['verdict']} | {r['runs']} | ![]({r['figure']}) |"
        for r in rows
    ]
    table = out_dir / "results.md"
    table.write_text("\n".join(lines) + "\n", "utf-8")
    content: dict[str, Any] = {"mode": mode, "claims": numbers, "table": rows}
    for label, result in done.ensembles.items():
        if label not in ran.ensembles and earlier is not None:
            content[label] = earlier[label]  # as it was written
            continue
        content[label] = {
            "summary": result.ok[0]["summary"] if result.ok else {},
            "analysis": result.results,
            "seeds": [
                {"seed": r["seed"], "summary": r.get("summary"), "analysis": r.get("analysis")}
                for r in result.runs
            ],
        }
    write_json(out_dir / "results.json", jsonable(content))
    written = [table, out_dir / "results.json"]
    try:
        from ..plotting.paper import comparison_figures
    except ImportError:
        return written
    return written + comparison_figures(ran, out_dir, numbers)


def _update(kept: dict[str, Any], new: dict[str, Any]) -> dict[str, Any]:
    """The claims' numbers: ``new`` where computed, ``kept`` for the rest, one level down
    too (the waves' figures come from ensembles and their angles from a study: a reproduce
    of the one keeps the other)."""
    out = dict(kept)
    for key, value in new.items():
        earlier = kept.get(key)
        both = isinstance(earlier, dict) and isinstance(value, dict)
        out[key] = earlier | value if both else value
    return out
