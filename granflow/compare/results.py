"""From the cases' results to the table's rows: each measured quantity against the
model's converged run (``error``) and against its closed form where one exists
(``closed_form_error``), with its cost and whether it is on its case's Pareto front."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from .cases import GAS_DISCS, HOPPER, QUANTITIES, SPEED, seeds
from .closed_form import ClosedForm
from .front import pareto_front

M_EFF = 0.5  # the collision's two unit masses
ABSOLUTE = {"restitution"}  # errors taken as differences: e may be near zero


def error(value: float, reference: float, quantity: str) -> float:
    """``|value - reference|`` for a restitution, ``|value / reference - 1|`` otherwise;
    NaN where either is missing (or the reference is zero)."""
    if not (math.isfinite(value) and math.isfinite(reference)):
        return math.nan
    if quantity in ABSOLUTE:
        return abs(value - reference)
    return abs(value / reference - 1.0) if reference != 0 else math.nan


def closed_value(form: ClosedForm | None, quantity: str) -> float:
    """What ``form`` says ``quantity`` is exactly; NaN where it says nothing."""
    if form is None:
        return math.nan
    exact = {
        "restitution": form.restitution,
        "contact_time": form.contact_time,
        "energy": 1.0 if form.conserves_energy else math.nan,
    }
    return exact.get(quantity, math.nan)


def rows(
    tasks: list[dict[str, Any]],
    results: Mapping[str, dict[str, Any]],
    forms: Mapping[str, ClosedForm | None],
) -> list[dict[str, Any]]:
    """One row per task (not the converged runs) and quantity, in the tasks' order, the
    front marked per case."""
    references = {(t["model"], t["case"]): results[t["key"]] for t in tasks if t["reference"]}
    seed = seeds()
    out = []
    for task in tasks:
        if task["reference"]:
            continue
        result = results[task["key"]]
        reference = references[(task["model"], task["case"])]
        for quantity in QUANTITIES[task["case"]]:
            value = float(result["values"].get(quantity, math.nan))
            ref = float(reference["values"].get(quantity, math.nan))
            exact = closed_value(forms.get(task["model"]), quantity)
            ok = result["status"] == "ok"
            out.append(
                {
                    "model": task["model"],
                    "integrator": task["integrator"],
                    "dt": task["dt"],
                    "dtype": task["dtype"],
                    "case": f"{task['case']}.{quantity}",
                    "error": error(value, ref, quantity),
                    "cost": float(result["cost"]) if ok else math.nan,
                    "value": value,
                    "noise": float(result["noise"].get(quantity, math.nan)),
                    "reference": ref,
                    "reference_noise": float(reference["noise"].get(quantity, math.nan)),
                    "closed_form": exact,
                    "closed_form_error": error(value, exact, quantity),
                    "particle_steps_per_s": 1.0 / result["cost"] if ok else math.nan,
                    "status": result["status"],
                    "seed": seed.get(task["case"]),
                    "warnings": result.get("warnings", ""),
                }
            )
    cases = dict.fromkeys(r["case"] for r in out)
    for case in cases:
        members = [r for r in out if r["case"] == case]
        flags = pareto_front([r["cost"] for r in members], [r["error"] for r in members])
        for r, flag in zip(members, flags, strict=True):
            r["front"] = bool(flag)
    return out


def describe(size: Mapping[str, Any], reference_dt: float) -> dict[str, str]:
    """What each case is, in words, for the report."""
    seed = seeds()
    return {
        "collision": f"two unit discs head-on at {SPEED:g} d0/s, no gravity",
        "gas": f"{GAS_DISCS} discs at v_rms = 2 d0/s in a 12 d0 box of line walls, "
        f"{size['gas_seconds']:g} s, seed {seed['gas']}",
        "hopper": f"{HOPPER} (200 particles, seed {seed['hopper']}) from its random start, "
        f"{size['hopper_seconds']:g} s, measured after {size['hopper_from']:g} s",
        "reference": f"the model's own run at dt = {reference_dt:g}",
    }
