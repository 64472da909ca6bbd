"""The paper's statement on rotation as a claim row: each measure of the paper's scenes
without rotation (the paper's model) against the same seeds with it, by the table's one rule
(``verdict``): fig1's discharge rate, the particles it leaves and its holes; fig3's probe
variance/mean, contrast, the spectrum's slopes below and above the transit frequency and its
jams over 340 s each (``fig3`` against ``fig3_rotation``); fig4's stagnant particles."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..ensemble import Estimate, number
from .numbers import fig1_numbers, flowing, jammed
from .patterns import ensemble_numbers
from .runs import Reproduction, RunResult
from .verdict import Part, judge, verdict
from .waves import figure_numbers

QUOTE = (
    "omission of the rotational degree of freedom for our model does only slightly change "
    "the results quantitatively"
)
PAIRS = {  # a part of the row -> (the ensemble without rotation, the one with it)
    "fig1": ("fig1", "fig1_rotation"),
    "fig3": ("fig3", "fig3_rotation"),
    "fig4": ("fig4", "fig4_rotation"),
}
FIG3_PARTS = {
    "variance_mean": "fig3 probe variance/mean",
    "contrast": "fig3 contrast",
    "low_band_slope": "fig3 low-band slope",
    "high_band_slope": "fig3 high-band slope",
    "jammed": "fig3 share of runs jammed",
}


def _fig3_numbers(result: RunResult) -> dict[str, Any]:
    """fig3's measures over its flowing runs, the spectrum's low-band slope (where its band
    was wide enough) and the share of its runs that jammed."""
    runs, stuck = flowing(result), jammed(result)
    share = Estimate.of([r in stuck for r in result.ok])
    low = Estimate.of(result.values("analysis", "spectrum_slope", runs))
    return ensemble_numbers(result, runs) | {
        "low_band_slope": low.mean,
        "low_band_slope_sem": low.sem,
        "jammed": share.mean,
        "jammed_sem": share.sem,
        "runs": len(result.ok),
    }


def _fig4_numbers(result: RunResult) -> dict[str, Any]:
    stagnant = Estimate.of(result.values("analysis", "stagnant_particles"))
    return {
        "seeds": [r["seed"] for r in result.ok],
        "stagnant": stagnant.mean,
        "stagnant_sem": stagnant.sem,
    }


def rotation_numbers(done: Reproduction) -> dict[str, Any] | None:
    """The ``rotation`` section of the claims: fig1 without and with rotation (each one's
    ``fig1_numbers`` and its holes), the discharge rate with rotation less the rate without,
    paired over the seeds both measured; fig3's and fig4's measures where both ran."""
    runs = done.ensembles
    if not all(x in runs for x in PAIRS["fig1"]):
        return None
    off, on = (runs[x] for x in PAIRS["fig1"])
    rates = [
        {r["seed"]: r["analysis"].get("discharge_rate") for r in result.ok} for result in (off, on)
    ]
    seeds = sorted(s for s in rates[0].keys() & rates[1].keys() if all(number(x[s]) for x in rates))
    paired = Estimate.of([rates[1][s] - rates[0][s] for s in seeds])
    out: dict[str, Any] = {
        "off": fig1_numbers(off),
        "on": fig1_numbers(on),
        "paired_seeds": seeds,
        "rate_difference": paired.mean,
        "rate_difference_sem": paired.sem,
        "holes": {"off": figure_numbers(off), "on": figure_numbers(on)},
    }
    for name, numbers_of in (("fig3", _fig3_numbers), ("fig4", _fig4_numbers)):
        if all(x in runs for x in PAIRS[name]):
            out[name] = {
                "labels": list(PAIRS[name]),
                "off": numbers_of(runs[PAIRS[name][0]]),
                "on": numbers_of(runs[PAIRS[name][1]]),
            }
    return out


def _estimate(n: dict[str, Any], key: str, count: int) -> Estimate:
    return Estimate(n.get(key), n.get(f"{key}_sem"), count)


def _pair(n: dict[str, Any], key: str, what: str) -> tuple[Part, str]:
    """Part and text of one measure with rotation against without."""
    off, on = n["off"], n["on"]
    a, b = _estimate(off, key, len(off["seeds"])), _estimate(on, key, len(on["seeds"]))
    return judge(f"{what} with rotation", b, a), f"{what} {a.text()} and {b.text()}"


def rotation_claim(numbers: dict[str, Any], add: Callable[..., None]) -> None:
    """The row, from ``numbers["rotation"]`` (``rotation_numbers``): reproduced where every
    measure is the same with rotation as without."""
    n = numbers.get("rotation")
    if n is None:
        return
    off, on = n["off"], n["on"]
    rate_off, rate_on = (
        _estimate(off, "discharge_rate", off["runs"]),
        _estimate(on, "discharge_rate", on["runs"]),
    )
    left_off, left_on = (
        _estimate(off, "left_at_100k", off["runs"]),
        _estimate(on, "left_at_100k", on["runs"]),
    )
    paired = Estimate(n["rate_difference"], n["rate_difference_sem"], len(n["paired_seeds"]))
    parts = [
        judge("discharge rate with rotation", rate_on, rate_off),
        judge("left at 100,000 steps with rotation", left_on, left_off),
    ]
    texts = [
        f"fig1, {on['runs']} seeds, {on['duration_s']:.0f} s each, spheres' inertia: discharge "
        f"rate {rate_off.text()} /s without rotation and {rate_on.text()} /s with it (paired "
        f"difference {paired.text()}); left at 100,000 steps {left_off.text()} and "
        f"{left_on.text()}"
    ]
    holes = n.get("holes", {})
    if holes and holes["off"].get("measured") and holes["on"].get("measured"):
        part, text = _pair(holes, "lab_speed", "fig1 holes' median speed in the lab (d0/s)")
        parts.append(part)
        texts.append(
            f"{text} ({holes['off']['holes_total']} and {holes['on']['holes_total']} holes)"
        )
    if "fig3" in n:
        fig3 = n["fig3"]
        pieces = [_pair(fig3, key, what) for key, what in FIG3_PARTS.items()]
        parts += [p for p, _ in pieces]
        texts.append(
            f"{' against '.join(fig3['labels'])} ({len(fig3['off']['seeds'])} and "
            f"{len(fig3['on']['seeds'])} flowing seeds of {fig3['off']['duration_s']:.0f} s): "
            + ", ".join(t for _, t in pieces)
        )
    if "fig4" in n:
        part, text = _pair(n["fig4"], "stagnant", "fig4 stagnant particles")
        parts.append(part)
        texts.append(f"{text} ({len(n['fig4']['off']['seeds'])} seeds)")
    add(
        f'Rotation: "{QUOTE}"',
        "; ".join(texts),
        verdict(parts),
        [x for pair in PAIRS.values() for x in pair],
        "fig1_rotation_outflow.png",
    )
