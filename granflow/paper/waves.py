"""The paper's statements on the density waves as claim rows, one per figure, from the holes
``granflow analyze`` tracks (``granflow.analysis.holes``): Fig. 1 (theta = 30 deg) and
Fig. 2 (theta = 10 deg), and the same measures against the opening angle (the ``waves``
study). Each direction is a part judged by the table's rule (``granflow.paper.verdict``):
a mean over seeds more than two seed standard errors from zero, the stated way."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..ensemble import Estimate, number
from .numbers import seconds, variance_over_mean
from .runs import Reproduction
from .verdict import Expected, Part, judge, verdict

FIG1_QUOTE = (
    "close to the outlet large holes appear which then propagate in an attenuated form upwards"
)
FIG2_QUOTE = "for small opening angles the density waves flow downwards"

MEASURES = {  # name in the claims -> key of granflow analyze, one number per run
    "holes": "holes_count",
    "lab_speed": "holes_lab_speed_median",
    "relative_speed": "holes_relative_speed_median",
    "up_relative_share": "holes_up_relative_share",
    "up_lab_share": "holes_up_lab_share",
    "attenuation": "holes_attenuation_per_d0",
    "attenuated_share": "holes_attenuated_share",
    "lifetime_s": "holes_lifetime_median_s",
    "material_speed": "material_speed_median",
    "kinematic_speed": "kinematic_speed_median",
    "kinematic_relative": "kinematic_relative_median",
    "contrast": "pattern_contrast",
}


def _measures(analyses: list[dict[str, Any]]) -> dict[str, Any]:
    """Each measure's mean over the runs and its seed standard error, and the holes of all
    the runs together."""
    out: dict[str, Any] = {}
    for name, key in MEASURES.items():
        est = Estimate.of([a.get(key) for a in analyses])
        out[name], out[f"{name}_sem"] = est.mean, est.sem
    ratio = Estimate.of([variance_over_mean(a) for a in analyses])
    out["variance_mean"], out["variance_mean_sem"] = ratio.mean, ratio.sem
    out["holes_total"] = sum(int(a.get("holes_count") or 0) for a in analyses)
    out["measured"] = any("holes_count" in a for a in analyses)  # older analyses have none
    return out


def figure_numbers(result: Any) -> dict[str, Any]:
    """The measures of one ensemble (``runs.RunResult``), with its seeds and duration."""
    return {
        "seeds": [r["seed"] for r in result.ok],
        "duration_s": seconds(result),
        "steady_s": Estimate.of(
            [_steady_length(r["analysis"].get("steady_window_s")) for r in result.ok]
        ).mean,
        **_measures([r["analysis"] for r in result.ok]),
    }


def _steady_length(window: Any) -> float | None:
    return float(window[1] - window[0]) if window and all(map(number, window)) else None


def theta_numbers(folder: Path) -> dict[str, Any]:
    """The measures of the ``waves`` study at each opening angle."""
    from ..study.beverloo import ok_rows

    rows = ok_rows(folder)[0]
    out: dict[str, Any] = {}
    for theta in sorted({r["theta"] for r in rows}, key=float):
        members = [r for r in rows if r["theta"] == theta]
        out[str(theta)] = {
            "seeds": sorted(r["seed"] for r in members),
            "duration_s": max(float(r.get("simulated_time") or 0.0) for r in members),
            **_measures(members),
        }
    return out


def waves_numbers(done: Reproduction) -> dict[str, Any]:
    """The ``waves`` section of the claims: per figure, and against the angle."""
    out: dict[str, Any] = {}
    for label in ("fig1", "fig2"):
        if label in done.ensembles:
            out[label] = figure_numbers(done.ensembles[label])
    if "waves" in done.studies:
        out["theta"] = theta_numbers(done.studies["waves"])
    return out


def _pm(n: dict[str, Any], name: str, digits: int = 2) -> str:
    return Estimate(n.get(name), n.get(f"{name}_sem"), 0).text(digits)


def _measured(n: dict[str, Any], label: str) -> str:
    if not n.get("measured", True):
        return (
            f"{label} ({len(n['seeds'])} seeds, {n['duration_s']:.0f} s): not measured, the "
            f"runs' analyses predate the hole detector (`granflow reproduce --only {label}` "
            "measures them)"
        )
    return (
        f"{label} ({len(n['seeds'])} seeds, {n['duration_s']:.0f} s, {_pm(n, 'steady_s')} s "
        f"steady each): {n['holes_total']} holes; median speed {_pm(n, 'lab_speed')} d0/s "
        f"in the lab and {_pm(n, 'relative_speed')} against the material (itself at "
        f"{_pm(n, 'material_speed')}); share moving up against the material "
        f"{_pm(n, 'up_relative_share')}, in the lab {_pm(n, 'up_lab_share')}; depth against "
        f"height {_pm(n, 'attenuation', 2)} per d0 (shallower higher up in "
        f"{_pm(n, 'attenuated_share')}); kinematic wave dq/dρ {_pm(n, 'kinematic_speed')} "
        f"d0/s, {_pm(n, 'kinematic_relative')} against the material"
    )


def _theta(waves: dict[str, Any]) -> str:
    theta = waves.get("theta", {})
    if not theta:
        return ""
    first = next(iter(theta.values()))
    series = ", ".join(
        f"{t}°: {_pm(w, 'lab_speed')} (against the material {_pm(w, 'relative_speed')})"
        for t, w in theta.items()
    )
    return (
        f"; median hole speed in the lab against θ ({len(first['seeds'])} seeds, "
        f"{first['duration_s']:.0f} s each): {series}"
    )


def _part(n: dict[str, Any], name: str, what: str, expected: Expected) -> Part:
    """One measure of a figure's holes against zero, by the table's rule."""
    measured = Estimate(n.get(name), n.get(f"{name}_sem"), len(n.get("seeds", [])))
    missing = "one seed: no error" if n.get("measured", True) else "not measured"
    return judge(what, measured, (0.0, 0.0), expected, missing=missing)


def fig1_verdict(n: dict[str, Any]) -> str:
    """Holes that rise (in the lab, and against the material, whose backflow the paper
    names) and grow shallower as they rise: three parts, each by the table's rule."""
    return verdict(
        [
            _part(n, "lab_speed", "speed in the lab (d0/s) upwards", "higher"),
            _part(n, "relative_speed", "speed against the material upwards", "higher"),
            _part(n, "attenuation", "depth against height falling", "lower"),
        ]
    )


def fig2_verdict(n: dict[str, Any]) -> str:
    """Holes that move down in the lab, by the table's rule."""
    return verdict([_part(n, "lab_speed", "speed in the lab (d0/s) downwards", "lower")])


def waves_claim(numbers: dict[str, Any], add: Callable[..., None]) -> None:
    """The two rows, from ``numbers["waves"]`` (``waves_numbers``)."""
    waves = numbers.get("waves", {})
    rows = (
        ("fig1", f'Fig. 1 (θ = 30°): "{FIG1_QUOTE}"', fig1_verdict, "waves_theta.png"),
        ("fig2", f'Fig. 2 (θ = 10°): "{FIG2_QUOTE}"', fig2_verdict, "fig2_space_time_density.png"),
    )
    for label, claim, judged, figure in rows:
        if label in waves:
            n = waves[label]
            add(claim, _measured(n, label) + _theta(waves), judged(n), [label, "waves"], figure)
