"""A study's outlet grid fitted to the 2D Beverloo law (``granflow.analysis.beverloo``): per
group of the other grid keys, the seed means of the steady discharge rate per outlet, the fit
with the exponent fixed at 3/2 and with it free, how well each fits given the seed errors,
and both again without the smallest outlet (``beverloo.json``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.beverloo import RHO, fit_beverloo, fit_beverloo_free
from ..ensemble import Estimate
from ..errors import SceneError
from ..io import write_json
from .table import read_table

OUTLET, RATE = "hopper.outlet", "discharge_rate"


def groups(rows: list[dict[str, Any]], others: list[str]) -> dict[str, list[dict[str, Any]]]:
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        label = ", ".join(f"{c} = {r.get(c)}" for c in others)
        groups.setdefault(label, []).append(r)
    return groups


def _both_fits(D: np.ndarray, W: np.ndarray, sigma: np.ndarray | None, g: float) -> dict[str, Any]:
    """The fits with the exponent fixed at 3/2 and free, each its numbers or why there is none."""
    out: dict[str, Any] = {}
    for name, fit in (("fixed", fit_beverloo), ("free", fit_beverloo_free)):
        try:
            out[name] = fit(D, W, sigma, rho=RHO, g=g).to_dict()
        except (ValueError, RuntimeError) as exc:
            out[name] = {"error": str(exc)}
    return out


def beverloo_fits(rows: list[dict[str, Any]], others: list[str], g: float) -> list[dict[str, Any]]:
    """Per group of the other grid keys: the seed means of the steady rate per outlet (runs
    without a steady state give none) and both Beverloo fits, weighted by the seed standard
    errors; again without the smallest outlet, the one nearest clogging; or why there is none."""
    fits = []
    for label, members in groups(rows, others).items():
        outlets = sorted({r[OUTLET] for r in members})
        stats = [Estimate.of([r.get(RATE) for r in members if r[OUTLET] == D]) for D in outlets]
        kept = [(D, s) for D, s in zip(outlets, stats, strict=True) if s.mean is not None]
        D = np.array([d for d, _ in kept], float)
        W = np.array([s.mean for _, s in kept], float)
        sems = [s.sem for _, s in kept]  # None from one seed: then the fit is unweighted
        weighted = bool(kept) and all(e is not None and e > 0 for e in sems)
        sigma = np.array(sems, float) if weighted else None
        entry: dict[str, Any] = {
            "group": label,
            "rho_per_d0_squared": RHO,
            "g": g,
            "outlet": D.tolist(),
            "rate_mean": W.tolist(),
            "rate_sem": sems,
            "rate_seeds": [s.n for _, s in kept],
        }
        entry.update(_both_fits(D, W, sigma, g))
        if D.size:
            entry["without_smallest"] = {"dropped_outlet": float(D[0])} | _both_fits(
                D[1:], W[1:], None if sigma is None else sigma[1:], g
            )
        fits.append(entry)
    return fits


def ok_rows(folder: Path, field: str = "study") -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The finished runs of a study folder and its ``sweep.json``; a folder without them is
    refused naming ``field``."""
    if (
        not (Path(folder) / "results.parquet").is_file()
        or not (Path(folder) / "sweep.json").is_file()
    ):
        raise SceneError(field, str(folder), "no results.parquet and sweep.json there")
    meta = json.loads((Path(folder) / "sweep.json").read_text("utf-8"))
    rows = read_table(Path(folder) / "results.parquet").to_pylist()
    return [r for r in rows if r["status"] == "ok"], meta


def write_fits(folder: Path, field: str = "study") -> Path | None:
    """``beverloo.json`` of a study with an outlet grid and discharge rates (else None)."""
    rows, meta = ok_rows(folder, field)
    columns = list(meta["columns"])
    if not rows or OUTLET not in columns or RATE not in rows[0]:
        return None
    fits = beverloo_fits(rows, [c for c in columns if c != OUTLET], float(meta["gravity"]))
    path = Path(folder) / "beverloo.json"
    write_json(path, fits)
    return path
