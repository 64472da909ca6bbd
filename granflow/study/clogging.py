"""A study's outlet grid read as a clogging experiment (``granflow.analysis.clogging``): per
group of the other grid keys (the size distribution), every seed's avalanches pooled per
outlet, their measures, and both proposed laws for the mean size against the outlet
(``granflow.analysis.clog_laws``), written to ``clogging.json``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.clog_laws import EXPONENTIAL, POWER, compare_laws, mean_size
from ..analysis.clogging import outlet_clogging
from ..inputs import read_npz
from ..io import write_json
from .beverloo import OUTLET, groups, ok_rows
from .runner import ARRAYS, run_dir

AVALANCHES = "avalanches"
PAPER_FILL = 1500  # the Fig. 1 hopper's fill: the jamming probability is given for it
PAPER_OUTLET = 8.0  # the paper's outlet, where the laws are extrapolated to


def pooled(folder: Path, members: list[dict[str, Any]], outlet: float) -> dict[str, np.ndarray]:
    """Every seed's avalanche arrays at ``outlet``, end to end, with each avalanche's seed."""
    parts: dict[str, list[np.ndarray]] = {}
    for r in sorted(members, key=lambda r: r["seed"]):
        if r[OUTLET] != outlet or not (run_dir(folder, r["key"]) / ARRAYS).is_file():
            continue
        arrays = read_npz(run_dir(folder, r["key"]) / ARRAYS, "study")
        if "avalanche_size" not in arrays:
            continue
        for name in ("avalanche_size", "arch_count", "arch_span"):
            parts.setdefault(name, []).append(arrays[name])
        parts.setdefault("seed", []).append(np.full(len(arrays["avalanche_size"]), r["seed"]))
    return {name: np.concatenate(values) for name, values in parts.items()}


def clogging_groups(
    folder: Path, rows: list[dict[str, Any]], others: list[str]
) -> list[dict[str, Any]]:
    """Per group of the other grid keys: each outlet's measures, both laws, and each law's
    mean size extrapolated to the paper's outlet."""
    out = []
    for label, members in groups(rows, others).items():
        outlets = sorted({r[OUTLET] for r in members})
        points, sizes = [], []
        for D in outlets:
            got = pooled(folder, members, D)
            if not len(got.get("avalanche_size", [])):
                continue
            points.append(
                outlet_clogging(D, got["avalanche_size"], got["arch_count"], got["arch_span"])
            )
            sizes.append(got["avalanche_size"])
        laws = compare_laws(np.array([p.outlet for p in points]), sizes)
        out.append(
            {
                "group": label,
                "outlets": [p.outlet for p in points],
                "mean_avalanche": [p.mean for p in points],
                "mean_avalanche_sem": [p.sem for p in points],
                "avalanches": [p.count for p in points],
                "points": [p.to_dict(PAPER_FILL) for p in points],
                "laws": laws,
                "at_paper_outlet": extrapolated(laws),
            }
        )
    return out


def extrapolated(laws: dict[str, Any]) -> dict[str, Any]:
    """Each law's mean avalanche at the paper's D = 8 (infinite past a critical outlet)."""
    if "error" in laws:
        return {}
    return {"outlet": PAPER_OUTLET} | {
        form: float(mean_size(form, laws[form]["params"], PAPER_OUTLET))
        for form in (POWER, EXPONENTIAL)
    }


def write_clogging(folder: Path, field: str = "study") -> Path | None:
    """``clogging.json`` of a study with an outlet grid whose runs logged avalanches (else
    None)."""
    rows, meta = ok_rows(folder, field)
    columns = list(meta["columns"])
    if not rows or OUTLET not in columns or rows[0].get(AVALANCHES) is None:
        return None
    entry = clogging_groups(Path(folder), rows, [c for c in columns if c != OUTLET])
    path = Path(folder) / "clogging.json"
    write_json(path, entry)
    return path
