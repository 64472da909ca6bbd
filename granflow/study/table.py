"""The study's tables: one row per run (``results``) and per grid point (``aggregate``),
each written atomically as Parquet with a CSV twin."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq

from ..ensemble import Estimate
from ..io import atomic_write

LEAD = ("seed",)
FIXED = ("status", "error", "wall_time_s", "state_sha256", "key")


def _cell(value: Any) -> Any:
    """A JSON value as a table cell: scalars as they are, lists and tables as JSON text."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return json.dumps(value, sort_keys=True)


def _is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, bool | int | float | str)


def row(task: dict[str, Any], files: dict[str, Any]) -> dict[str, Any]:
    """One run's row: seed, grid cells, status, error, timing, hash, summary, analysis."""
    summary = files.get("summary", {})
    error = files.get("error")
    out: dict[str, Any] = {"seed": task["seed"], **task["cells"]}
    out["status"] = "failed" if error or not summary else "ok"
    message = (error or {}).get("error") or files.get("lost")
    out["error"] = message if out["status"] == "failed" else None
    out["wall_time_s"] = summary.get("wall_time_s", (error or {}).get("task_time_s"))
    out["state_sha256"] = summary.get("state_sha256")
    out["key"] = task["key"]
    for name, value in summary.items():
        out.setdefault(name, _cell(value))
    for name, value in files.get("analysis", {}).items():
        if _is_scalar(value):
            out[name if name not in out else f"analysis.{name}"] = value
    return out


def _column(values: list[Any]) -> pa.Array[Any]:
    """A column, numbers as float64 where ints and floats mix, text where types mix."""
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        if not all(isinstance(v, int) for v in present):
            return pa.array([None if v is None else float(v) for v in values], pa.float64())
    try:
        column: pa.Array[Any] = pa.array(values)  # of the type pyarrow infers
        return column
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        return pa.array([None if v is None else str(v) for v in values], pa.string())


def to_table(rows: list[dict[str, Any]]) -> pa.Table:
    """Rows (dicts) as a table with the union of their columns, in first-seen order."""
    names = list(dict.fromkeys(name for r in rows for name in r))
    return pa.table({name: _column([r.get(name) for r in rows]) for name in names})


def _numeric(table: pa.Table, skip: Iterable[str]) -> list[str]:
    skip = set(skip)
    return [
        f.name
        for f in table.schema
        if f.name not in skip and (pa.types.is_integer(f.type) or pa.types.is_floating(f.type))
    ]


def aggregate(table: pa.Table, columns: list[str]) -> pa.Table:
    """Per grid point: runs, failed, and for each numeric metric over the ok runs its
    ``Estimate``: mean, seed standard error and n, NaN where there is none (a sem from one
    run, a mean from none)."""
    rows = table.to_pylist()
    metrics = _numeric(table, ["seed", *columns])
    groups: dict[tuple[str, ...], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(json.dumps(r.get(c)) for c in columns), []).append(r)
    out = []
    for members in groups.values():
        entry: dict[str, Any] = {c: members[0].get(c) for c in columns}
        ok = [r for r in members if r["status"] == "ok"]
        entry["runs"], entry["failed"] = len(members), len(members) - len(ok)
        for m in metrics:
            estimate = Estimate.of([r.get(m) for r in ok])
            entry[f"{m}.mean"], entry[f"{m}.sem"] = estimate.floats()
            entry[f"{m}.n"] = estimate.n
        out.append(entry)
    return to_table(out)


def write_table(table: pa.Table, folder: Path, stem: str) -> list[Path]:
    """``folder/stem.parquet`` and ``folder/stem.csv``, each written atomically."""
    parquet, csv = folder / f"{stem}.parquet", folder / f"{stem}.csv"
    atomic_write(parquet, lambda handle: pq.write_table(table, handle))
    atomic_write(csv, lambda handle: pa_csv.write_csv(table, handle))
    return [parquet, csv]


def read_table(path: Path) -> pa.Table:
    """A table written by ``write_table``."""
    return pq.read_table(path)
