"""The ``clogging`` study as the paper's arching statement and the field's question: the
mean avalanche between clogs against the outlet for poly- and monodisperse discs
(``claims.clogging``), which of the two proposed laws the data prefer, whether equal sizes
clog more (a larger critical outlet D_0), and the laws extrapolated to the paper's D = 8
against the jams of the refilled 340 s runs (the ``fig3`` ensemble)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.clog_laws import EXPONENTIAL, FORMS, POWER
from ..ensemble import Estimate
from .verdict import judge, verdict

QUOTE = (
    "If it is too small the flow of sand can entirely stop due to arching. The critical "
    "diameter D_0 when this arching sets in has been studied before with similar techniques "
    "[26] where it was found that D_0 is larger when the particles have the same size."
)
GROUPS = {"sizes = polydisperse": "polydisperse", "sizes = monodisperse": "monodisperse"}
THRESHOLD = 100.0  # particles: D_0 is read as the outlet where <s> reaches this


def _outlet_at(entry: dict[str, Any], level: float) -> float | None:
    """The outlet where the measured <s> first reaches ``level``, interpolated in log <s>
    between the two outlets around it (None when it never does)."""
    D = np.array(entry["outlets"], float)
    s = np.array([math.nan if m is None else m for m in entry["mean_avalanche"]], float)
    above = np.flatnonzero(s >= level)
    if not len(above) or above[0] == 0:
        return None
    k = int(above[0])
    x0, x1, y0, y1 = D[k - 1], D[k], math.log(s[k - 1]), math.log(s[k])
    return float(x0 + (math.log(level) - y0) * (x1 - x0) / (y1 - y0))


def jams_at_paper_outlet(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The refilled D = 8 hopper's own clogging from its runs' analyses (the ``fig3``
    ensemble's, 340 s each): particles out per jam (a jam ends a run), with a Poisson error
    on the count of jams."""
    out = sum(int(r.get("particles_discharged") or 0) for r in runs)
    jams = sum(1 for r in runs if r.get("jammed_at_s") is not None)
    per_jam = out / jams if jams else None
    return {
        "runs": len(runs),
        "particles_out": out,
        "jams": jams,
        "particles_per_jam": per_jam,
        "particles_per_jam_err": None if per_jam is None else per_jam / math.sqrt(jams),
    }


def clogging_numbers(folder: Path, fig3: list[dict[str, Any]] | None) -> dict[str, Any]:
    """``claims.clogging``: per size distribution the outlets, <s> with its error, the count
    of avalanches behind each mean, both laws and their comparison, D_0 (where <s> reaches
    ``THRESHOLD``); and the D = 8 check against the jams of the fig3 runs' analyses
    (``fig3``), where they are at hand."""
    path = Path(folder) / "clogging.json"
    if not path.is_file():
        return {}
    out: dict[str, Any] = {"threshold": THRESHOLD}
    for entry in json.loads(path.read_text("utf-8")):
        name = GROUPS.get(entry["group"], entry["group"] or "all")
        out[name] = {
            "outlets": entry["outlets"],
            "mean_avalanche": entry["mean_avalanche"],
            "mean_avalanche_sem": entry["mean_avalanche_sem"],
            "avalanches": entry["avalanches"],
            "points": entry["points"],
            "fits": entry["laws"],
            "d0": _outlet_at(entry, THRESHOLD),
            "at_paper_outlet": entry["at_paper_outlet"],
        }
    if fig3:
        out["paper_outlet_jams"] = jams_at_paper_outlet(fig3)
    return out


def log_ratio(mono: dict[str, Any], poly: dict[str, Any]) -> Estimate:
    """ln(<s> monodisperse / <s> polydisperse), weighted over the outlets both measured (each
    outlet's error from the two relative errors): below zero where equal sizes clog more,
    which is what a larger D_0 means at equal outlets."""
    values, weights = [], []
    for D in sorted(set(mono["outlets"]) & set(poly["outlets"])):
        (m, m_err), (p, p_err) = _at(mono, D), _at(poly, D)
        if not (m and p and m_err and p_err):
            continue
        values.append(math.log(m / p))
        weights.append(1.0 / ((m_err / m) ** 2 + (p_err / p) ** 2))
    if not values:
        return Estimate(None, None, 0)
    w = np.array(weights)
    return Estimate(float(np.dot(w, values) / w.sum()), float(w.sum() ** -0.5), len(values))


def _at(entry: dict[str, Any], D: float) -> tuple[float | None, float | None]:
    k = entry["outlets"].index(D)
    return entry["mean_avalanche"][k], entry["mean_avalanche_sem"][k]


def _laws_text(name: str, n: dict[str, Any]) -> str:
    fits = n["fits"]
    if "error" in fits:
        return f"{name}: no fit ({fits['error']})"
    p, e = fits[POWER]["params"], fits[POWER]["errors"]
    a, a_err = fits[EXPONENTIAL]["params"]["a"], fits[EXPONENTIAL]["errors"]["a"]
    bound = " (at its search bound)" if fits[POWER].get("at_bound") else ""
    top, span = max(n["outlets"]), max(n["outlets"]) - min(n["outlets"])
    far = (
        f": D_c lies {p['D_c'] - top:.0f} d0 past the largest outlet, where the power law "
        "grows as exp(gamma D / D_c), an exponential in D: no divergence in reach"
        if p["D_c"] - top > 2 * span
        else ""
    )
    return (
        f"{name}: {fits['verdict']}; D_c = {Estimate(p['D_c'], e['D_c'], 2).text(3)}, gamma = "
        f"{Estimate(p['gamma'], e['gamma'], 2).text(3)}{bound}{far}; a = "
        f"{Estimate(a, a_err, 2).text(3)}"
    )


def clogging_claims(numbers: dict[str, Any], add: Callable[..., None]) -> None:
    """Two rows: the D_0 statement (monodisperse against polydisperse at equal outlets),
    and the laws with the D = 8 check."""
    n = numbers.get("clogging")
    if not n or "polydisperse" not in n or "monodisperse" not in n:
        return
    poly, mono = n["polydisperse"], n["monodisperse"]
    ratio = log_ratio(mono, poly)

    def means(entry: dict[str, Any]) -> str:
        return ", ".join(
            f"{D:g}: {Estimate(m, e, c).text(3)} ({c})"
            for D, m, e, c in zip(
                entry["outlets"],
                entry["mean_avalanche"],
                entry["mean_avalanche_sem"],
                entry["avalanches"],
                strict=True,
            )
        )

    d0 = f"D_0 (<s> = {THRESHOLD:g}) {_d(mono['d0'])} monodisperse, {_d(poly['d0'])} polydisperse"
    part = judge("ln(<s> mono / <s> poly), weighted over the outlets", ratio, (0.0, 0.0), "lower")
    add(
        f'Arching: "{QUOTE}"',
        f"mean avalanche <s> ± error (avalanches) per outlet D; monodisperse {means(mono)}; "
        f"polydisperse {means(poly)}; {d0}",
        verdict([part]),
        ["clogging"],
        "clogging_mean.png",
    )
    check = n.get("paper_outlet_jams")
    jams = ""
    if check and check["particles_per_jam"] is not None:
        jams = (
            f"; at D = 8 the refilled 340 s runs gave {check['jams']} jams in "
            f"{check['particles_out']} particles out: "
            f"{check['particles_per_jam']:,.0f} ± {check['particles_per_jam_err']:,.0f} a jam"
        )
    at8 = poly.get("at_paper_outlet") or {}
    extrapolated = (
        f"; extrapolated to D = 8 (polydisperse): {FORMS[POWER]} gives "
        f"{_big(at8.get(POWER))}, {FORMS[EXPONENTIAL]} gives {_big(at8.get(EXPONENTIAL))}"
        if at8
        else ""
    )
    add(
        "Clogging beyond the paper: a critical outlet where <s> diverges (Zuriguel et al. "
        "2005) or none, <s> ~ exp(a D^2) (Thomas & Durian 2015)",
        f"{_laws_text('polydisperse', poly)}; {_laws_text('monodisperse', mono)}"
        f"{extrapolated}{jams}",
        "measured (no claim of the paper)",
        ["clogging"],
        "clogging_survival.png",
    )


def _d(value: float | None) -> str:
    return "beyond the outlets run" if value is None else f"{value:.2f}"


def _big(value: float | None) -> str:
    if value is None:
        return "n/a"
    return "infinite (past D_c)" if math.isinf(value) else f"{value:.3g}"
