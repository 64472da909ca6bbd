"""The paper's claims, each checked against an ensemble of runs: a table with a verdict per
claim (``results.md``), the numbers (``results.json``: every run's, and the ensemble numbers
under ``claims``) and the comparison figures. A verdict compares within two combined
standard errors (``numbers.AGREE_SIGMAS``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..analysis.spectrum import PAPER_SLOPE
from ..ensemble import Estimate, number, seed_list
from ..io import write_json
from ..record.jsonable import jsonable
from .clogging import clogging_claims
from .numbers import (
    AGREE_SIGMAS,
    agree,
    claim_numbers,
    flowing,
    high_band,
    jammed,
    relative_variance,
    seconds,
    seeds_text,
)
from .rotation import rotation_claim
from .runs import JAM_AFTER, Reproduction

PAPER_FIG4_REMAINING = 314  # Fig. 4: particles left at theta = 150 degrees


def _verdict(ok: bool | None, yes: str = "reproduced", no: str = "not reproduced") -> str:
    return "not decidable" if ok is None else (yes if ok else no)


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def _pm(mean: Any, err: Any, digits: int = 3) -> str:
    return _fmt(mean, digits) + ("" if err is None else f" ± {_fmt(err, 2)}")


def claims(done: Reproduction, numbers: dict[str, Any]) -> list[dict[str, str]]:
    """One row per claim of the paper: the claim, what the ensemble measured, the verdict,
    how to redo it, and its figure."""
    runs = done.ensembles
    rows: list[dict[str, str]] = []

    def add(claim: str, measured: str, verdict: str, labels: list[str], figure: str) -> None:
        present = [label for label in labels if label in runs or label in done.studies]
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
            _verdict(n["flowing_at_140k"] * 2 > n["runs"] if n["runs"] else None),
            ["fig1"],
            "fig1_snapshots.png",
        )
    rotation_claim(numbers, add)
    clogging_claims(numbers, add)
    waves_claim(done, numbers, add)
    if "spectrum" in numbers:
        spectrum_claim(numbers["spectrum"], add)
    friction_claims(done, add)
    if "fig4" in runs:
        r = runs["fig4"]
        left = Estimate.of(r.values("summary", "particles_remaining"))
        stagnant = Estimate.of(r.values("analysis", "stagnant_particles"))
        add(
            f"Fig. 4: θ = 150°, stagnant zones; {PAPER_FIG4_REMAINING} particles remain",
            f"{seeds_text(r)}, {seconds(r):.0f} s: {left.text()} of the 400 poured remain "
            f"(the paper gives no fill; the scene's is chosen), {stagnant.text()} of them "
            "stagnant over the last 2 s",
            _verdict(agree(left, (PAPER_FIG4_REMAINING, 0.0)), "consistent", "differs"),
            ["fig4"],
            "fig4_stagnant.png",
        )
    dt_claim(done, add)
    if numbers.get("beverloo", {}).get("C") is not None:
        b = numbers["beverloo"]
        exponent = agree(Estimate(b["exponent_free"], b["exponent_free_err"], 2), (1.5, 0.0))
        verdict = _verdict(exponent, "exponent consistent with 3/2", "exponent differs from 3/2")
        if number(b["chi2_per_dof"]) and b["chi2_per_dof"] > 3:
            verdict += (
                f"; the law misses the seed means by more than their errors (χ²/dof "
                f"{b['chi2_per_dof']:.1f})"
            )
        add(
            "Outflow (beyond the paper): the 2D Beverloo law W = C ρ √g (D − k)^{3/2}",
            f"outlets {b['outlets'][0]:g}–{b['outlets'][-1]:g} d0, {len(b['seeds'])} seeds "
            f"each: C = {_pm(b['C'], b['C_err'])}, k = {_pm(b['k'], b['k_err'])} d0, "
            f"χ²/dof = {_fmt(b['chi2_per_dof'])}; exponent free: "
            f"{_pm(b['exponent_free'], b['exponent_free_err'])}",
            verdict,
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
            "observed" if stuck else "not observed",
            ["fig3"],
            "fig3_probe_density.png",
        )
    return rows


def waves_claim(done: Reproduction, numbers: dict[str, Any], add: Any) -> None:
    """Claim 1: holes travel upwards (the k-omega split and the correlation lag)."""
    runs = done.ensembles
    parts = []
    for label in ("fig1", "fig2"):
        if label in runs:
            r = runs[label]
            up = Estimate.of(r.values("analysis", "wave_up_fraction"))
            parts.append(
                f"{label} ({seeds_text(r)}, {seconds(r):.0f} s): share of k-ω power moving up "
                f"{up.text(2)}, up {Estimate.of(r.values('analysis', 'wave_up_speed')).text(2)} "
                f"and down {Estimate.of(r.values('analysis', 'wave_down_speed')).text(2)} d0/s; "
                "the correlation lag gives "
                f"{Estimate.of(r.values('analysis', 'wave_speed')).text(2)} d0/s where the "
                f"material moves at {Estimate.of(r.values('analysis', 'axis_flow_speed')).text(2)}"
            )
    waves = numbers.get("waves", {})
    if waves:
        shares = ", ".join(
            f"{theta}°: {_pm(w['up_fraction'], w['up_fraction_sem'], 2)}"
            for theta, w in waves.items()
        )
        first = next(iter(waves.values()))
        parts.append(
            f"the share moving up against θ ({len(first['seeds'])} seeds, "
            f"{first['duration_s']:.0f} s each): {shares}"
        )
    if not parts:
        return
    fig1_up = (
        Estimate.of(runs["fig1"].values("analysis", "wave_up_fraction")) if "fig1" in runs else None
    )
    mostly_up = fig1_up is not None and fig1_up.mean is not None and fig1_up.mean > 0.5
    half = [
        f"{t}°"
        for t, w in waves.items()
        if number(w.get("up_fraction")) and w["up_fraction"] >= 0.4
    ]
    verdict = (
        "reproduced"
        if mostly_up
        else "not reproduced at θ = 30°: most power moves down with the flow"
        + (f"; about half moves up at {', '.join(half)}" if half else "")
    )
    add(
        "Figs. 1, 2: low-density holes near the outlet travel upwards",
        "; ".join(parts),
        verdict,
        ["fig1", "fig2", "waves"],
        "fig2_space_time_density.png",
    )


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
    ok = agree(Estimate(n["low_band_slope"], n["low_band_slope_err"], 2), PAPER_SLOPE)
    add(
        f"Fig. 3: 1/f^α spectrum 6 d0 above the outlet with refill, slope {PAPER_SLOPE[0]} ± "
        f"{PAPER_SLOPE[1]}",
        f"{len(n['seeds'])} flowing seeds of {n['run_s']:.0f} s ({_fmt(n['duration_s'])} s of "
        f"steady series each; jammed: {seed_list(n['jammed_seeds']) or 'none'}): {low}; "
        f"{high}{whole}",
        "not measurable" if n["low_band_slope"] is None else _verdict(ok, "consistent", "differs"),
        ["fig3"],
        "fig3_spectrum.png",
    )


def friction_claims(done: Reproduction, add: Any) -> None:
    """Claims 3 and 4: without static friction, or with smooth or frictionless walls, the
    density is homogeneous (less relative variance) and the spectrum differs."""
    runs = done.ensembles
    if "fig3" not in runs:
        return
    base = runs["fig3"]
    base_var = relative_variance(base, flowing(base))
    base_high = high_band(base, "high_band_slope", flowing(base))
    for labels, claim in (
        (
            ["fig3_no_friction"],
            "No static friction (μ = 0, γs ≪ γ): the outflow's density is homogeneous",
        ),
        (
            ["fig3_smooth_walls", "fig3_frictionless_walls"],
            "Smooth walls, or no wall friction: no density waves, a different spectrum",
        ),
    ):
        present = [x for x in labels if x in runs]
        if not present:
            continue
        parts, lower = [], []
        for label in present:
            r = runs[label]
            var = relative_variance(r, flowing(r))
            high = high_band(r, "high_band_slope", flowing(r))
            parts.append(
                f"{label} ({seeds_text(r, flowing(r))}, {seconds(r):.0f} s): probe variance/mean "
                f"{var.text()}, high-band slope {high.text()}"
            )
            if var.mean is not None and base_var.mean is not None and var.sem and base_var.sem:
                lower.append(
                    base_var.mean - var.mean > AGREE_SIGMAS * math.hypot(var.sem, base_var.sem)
                )
        parts.append(
            f"with friction (fig3, {seeds_text(base, flowing(base))}): {base_var.text()}, "
            f"high-band slope {base_high.text()}"
        )
        verdict = _verdict(all(lower) if lower else None)
        add(claim, "; ".join(parts), verdict, present + ["fig3"], "spectra_compare.png")


def dt_claim(done: Reproduction, add: Any) -> None:
    """Claim 6: the spectrum does not change with dt below 5e-4 s."""
    runs = done.ensembles
    present = [x for x in ("fig3_dt1e-4", "fig3", "fig3_dt4e-4") if x in runs]
    if len(present) < 2:
        return
    parts, highs = [], []
    for label in present:
        r = runs[label]
        high = high_band(r, "high_band_slope", flowing(r))
        highs.append(high)
        dt = r.ok[0]["summary"]["dt"] if r.ok else None
        parts.append(
            f"dt = {_fmt(dt)} ({seeds_text(r, flowing(r))}, {seconds(r):.0f} s): high-band slope "
            f"{high.text()}, variance/mean {relative_variance(r, flowing(r)).text()}"
        )
    same = [agree(h, highs[0]) for h in highs[1:]]
    verdict = _verdict(None if None in same else all(same), "consistent", "differs")
    add(
        "The spectrum does not change for dt < 5·10⁻⁴ s (velocity Verlet here)",
        "; ".join(parts),
        verdict,
        present,
        "dt_spectra.png",
    )


def write_report(done: Reproduction, out_dir: Path, quick: bool = False) -> list[Path]:
    """``results.md``, ``results.json`` and the comparison figures in ``out_dir``; both
    files say which mode (full or quick) produced them."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    numbers = claim_numbers(done)
    rows = claims(done, numbers)
    mode = "quick" if quick else "full"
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
    return written + comparison_figures(done, out_dir, numbers)
