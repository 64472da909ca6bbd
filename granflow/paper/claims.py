"""The paper's claims, each checked against an ensemble of runs: one row per claim with
what was measured and a verdict (``results.results`` writes them as ``results.md`` and
``results.json``; the rows on fig3's variants are ``variants``'). Every verdict is
``verdict.verdict`` of parts judged by ``verdict.judge``: the one rule from numbers to words.
"""

from __future__ import annotations

import math
from typing import Any

from ..analysis.spectrum import PAPER_SLOPE
from ..ensemble import Estimate, seed_list
from .clogging import clogging_claims
from .fig4 import fig4_claim
from .numbers import jammed, seconds
from .patterns import pattern_claims
from .rotation import rotation_claim
from .runs import JAM_AFTER, Reproduction
from .variants import dt_claim, friction_claims
from .verdict import Part, judge, verdict
from .verdict import fmt as _fmt
from .verdict import pm as _pm
from .waves import waves_claim


def claims(done: Reproduction, numbers: dict[str, Any]) -> list[dict[str, str]]:
    """One row per claim of the paper: the claim, what the ensemble measured, the verdict,
    how to redo it, and its figure."""
    runs = done.ensembles
    rows: list[dict[str, str]] = []

    def add(claim: str, measured: str, verdict: str, labels: list[str], figure: str) -> None:
        present = [x for x in labels if x in runs or x in done.studies or x in numbers]
        commands = [
            f"`{runs[x].ensemble.command()}`" if x in runs else f"`granflow sweep {x}`"
            for x in present
        ]
        rows.append(
            {
                "claim": claim,
                "measured": measured,
                "verdict": verdict,
                "runs": "; ".join(commands),
                "figure": figure,
            }
        )

    if "fig1" in numbers:
        n = numbers["fig1"]
        add(
            "Fig. 1: the hopper of about 1500 particles (θ = 30°, D = 8 d0) still flows at "
            "140,000 steps",
            f"{n['runs']} seeds, {n['duration_s']:.0f} s each: {n['flowing_at_140k']} of "
            f"{n['runs']} still flowing at {n['steps']:,} steps; left "
            f"{_pm(n['left_at_100k'], n['left_at_100k_sem'])} at 100,000 and "
            f"{_pm(n['left_at_140k'], n['left_at_140k_sem'])} at {n['steps']:,}; discharge rate "
            f"{_pm(n['discharge_rate'], n['discharge_rate_sem'])} /s (each fit ± "
            f"{_fmt(n['discharge_rate_fit_err'], 2)})",
            verdict(
                [
                    judge(
                        "share of seeds still flowing",
                        Estimate(n["flowing_share"], n["flowing_share_sem"], n["runs"]),
                        (0.0, 0.0),
                        "higher",
                    )
                ]
            ),
            ["fig1"],
            "fig1_snapshots.png",
        )
    rotation_claim(numbers, add)
    clogging_claims(numbers, add)
    waves_claim(numbers, add)
    if "spectrum" in numbers:
        spectrum_claim(numbers["spectrum"], add)
    friction_claims(done, add)
    pattern_claims(done, numbers, add)
    fig4_claim(done, numbers, add)
    dt_claim(done, add)
    if numbers.get("beverloo", {}).get("C") is not None:
        b = numbers["beverloo"]
        rest = b.get("without_smallest", {})
        verdict_text = verdict(beverloo_parts(b))
        add(
            "Outflow (beyond the paper): the 2D Beverloo law W = C ρ √g (D − k)^{3/2}",
            f"steady rates at outlets {b['outlets'][0]:g}–{b['outlets'][-1]:g} d0, "
            f"{len(b['seeds'])} seeds each: C = {_pm(b['C'], b['C_err'])}, k = "
            f"{_pm(b['k'], b['k_err'])} d0, χ²/dof = {_fmt(b['chi2_per_dof'])}; exponent free: "
            f"{_pm(b['exponent_free'], b['exponent_free_err'])}; without D = "
            f"{_fmt(rest.get('dropped_outlet'))}: C = {_pm(rest.get('C'), rest.get('C_err'))}, "
            f"k = {_pm(rest.get('k'), rest.get('k_err'))} d0, χ²/dof = "
            f"{_fmt(rest.get('chi2_per_dof'))}, exponent free "
            f"{_pm(rest.get('exponent_free'), rest.get('exponent_free_err'))} (errors scaled "
            "by √(χ²/dof) where it exceeds 1)",
            verdict_text,
            ["beverloo"],
            "beverloo.png",
        )
    if "fig3" in runs:
        r = runs["fig3"]
        stuck = jammed(r)
        dts = [runs[x] for x in ("fig3_dt1e-4", "fig3_dt4e-4") if x in runs]
        more = sum(len(jammed(x)) for x in dts), sum(len(x.ok) for x in dts)
        add(
            "Too small an outlet stops the flow by arching (D = 8 d0 with refill)",
            f"{len(stuck)} of {len(r.ok)} runs of {seconds(r):.0f} s jammed (seeds "
            f"{', '.join(str(x['seed']) for x in stuck) or 'none'}; a jam: no discharge for "
            f"{JAM_AFTER:g} s, after "
            f"{', '.join(_fmt(x['analysis'].get('jammed_at_s')) + ' s' for x in stuck) or '-'})"
            + (f"; {more[0]} of {more[1]} runs of 60 s at dt = 1e-4 and 4e-4" if dts else ""),
            verdict(
                [
                    judge(
                        "share of runs jammed",
                        Estimate.of([x in stuck for x in r.ok]),
                        (0.0, 0.0),
                        "higher",
                    )
                ]
            ),
            ["fig3"],
            "fig3_probe_density.png",
        )
    return rows


def spectrum_claim(n: dict[str, Any], add: Any) -> None:
    """Claim 2: the probe's spectrum falls as 1/f^2.7."""
    low = (
        f"low band {_pm(n['low_band_slope'], n['low_band_slope_err'])} (seed error "
        f"{_fmt(n['low_band_slope_seed_sem'], 2)}, band edges "
        f"{_fmt(n['low_band_slope_band_err'], 2)}, "
        f"each fit {_fmt(n['low_band_slope_fit_err'], 2)}) on "
        f"[{n['low_band_hz'][0]:.3g}, {n['low_band_hz'][1]:.3g}] Hz ({n['low_band_bins']} bins, "
        f"{n['low_band_decades']:.2f} decades) in {len(n['measurable_seeds'])} seeds"
        if n["low_band_slope"] is not None
        else f"low band: not measurable at this duration ({n['low_band_note']})"
    )
    high = (
        f"above the transit frequency [{n['high_band_hz'][0]:.3g}, {n['high_band_hz'][1]:.3g}] "
        f"Hz the data fall as {_pm(n['high_band_slope'], n['high_band_slope_err'])} and the "
        f"null model as {_pm(n['null_high_band_slope'], n['null_high_band_slope_err'])}; null "
        f"variance / data's {_pm(n['null_variance_ratio'], n['null_variance_ratio_sem'])}"
        if n["high_band_hz"]
        else "no band above the transit frequency"
    )
    whole = (
        f"; one line through every bin (the paper's way) gives "
        f"{_pm(n['all_bins_slope'], n['all_bins_slope_err'])}"
        if n.get("all_bins_slope") is not None
        else ""
    )
    slope = Estimate(n["low_band_slope"], n["low_band_slope_err"], len(n["measurable_seeds"]))
    part = judge("low-band slope", slope, PAPER_SLOPE, missing="not measurable")
    add(
        f"Fig. 3: 1/f^α spectrum 6 d0 above the outlet with refill, slope {PAPER_SLOPE[0]} ± "
        f"{PAPER_SLOPE[1]}",
        f"{len(n['seeds'])} flowing seeds of {n['run_s']:.0f} s ({_fmt(n['duration_s'])} s of "
        f"steady series each; jammed: {seed_list(n['jammed_seeds']) or 'none'}): {low}; "
        f"{high}{whole}",
        verdict([part]),
        ["fig3"],
        "fig3_spectrum.png",
    )


def beverloo_parts(b: dict[str, Any]) -> list[Part]:
    """The Beverloo row's parts: the free exponent against 3/2 and the fixed fit's chi2/dof
    against 1 (its error sqrt(2 / dof)), with every outlet and without the smallest."""
    parts = []
    for name, n in (("all outlets", b), ("without the smallest", b.get("without_smallest", {}))):
        outlets = len(b["outlets"]) - (name != "all outlets")
        dof = outlets - 2
        chi2 = n.get("chi2_per_dof")
        parts.append(
            judge(
                f"{name}, exponent",
                Estimate(n.get("exponent_free"), n.get("exponent_free_err"), outlets),
                (1.5, 0.0),
            )
        )
        spread = math.sqrt(2.0 / dof) if dof > 0 and chi2 is not None else None
        parts.append(judge(f"{name}, χ²/dof", Estimate(chi2, spread, outlets), (1.0, 0.0)))
    return parts
