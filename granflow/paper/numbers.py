"""The ensemble numbers behind the paper's claims (the ``claims`` section of
``results.json``): every number a mean over seeds with its seed standard error (std with
ddof = 1 over sqrt n), stated with the seeds and the duration; where a run has its own error
(a fit's), its mean over the seeds is kept beside it."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..ensemble import Estimate, number, seed_list
from .runs import Reproduction, RunResult

HIGH_BAND_MIN_RATIO = 2.0  # a high-band slope needs a band of a factor 2 in frequency or more


def seeds_text(result: RunResult, runs: list[dict[str, Any]] | None = None) -> str:
    """``n seeds (1–4)`` of an ensemble's finished runs (or of ``runs``)."""
    chosen = result.ok if runs is None else runs
    if not chosen:
        return "no finished run"
    return f"{len(chosen)} seeds ({seed_list([r['seed'] for r in chosen])})"


def seconds(result: RunResult) -> float:
    """Simulated seconds of each run (the longest of the ensemble's runs)."""
    times = [r["summary"].get("simulated_time") for r in result.ok]
    return float(max((t for t in times if number(t)), default=0.0))


def variance_over_mean(analysis: dict[str, Any]) -> float | None:
    """One run's probe variance/mean (None without both, or with an empty probe)."""
    v: Any = analysis.get("density_probe_var")
    m: Any = analysis.get("density_probe_mean")
    return float(v / m) if number(v) and number(m) and m > 0 else None


def relative_variance(result: RunResult, runs: list[dict[str, Any]] | None = None) -> Estimate:
    """The probe's variance/mean over an ensemble's finished runs (or ``runs``)."""
    return Estimate.of(
        [variance_over_mean(r["analysis"]) for r in (result.ok if runs is None else runs)]
    )


def high_band(result: RunResult, key: str, runs: list[dict[str, Any]]) -> Estimate:
    """``key`` (the data's or the null model's high-band slope) over the runs whose band
    above the transit frequency spans ``HIGH_BAND_MIN_RATIO`` or more: a faster flow, or a
    coarser dt with its lower Nyquist frequency, can leave a sliver too narrow for a slope."""
    wide = [
        r
        for r in runs
        if (band := r["analysis"].get("high_band_hz")) and band[1] >= HIGH_BAND_MIN_RATIO * band[0]
    ]
    return Estimate.of(result.values("analysis", key, wide))


def jammed(result: RunResult) -> list[dict[str, Any]]:
    """The runs of an ensemble that ended jammed (no discharge for ``JAM_AFTER`` s)."""
    return [
        r
        for r in result.ok
        if r["summary"].get("stopped") or r["analysis"].get("jammed_at_s") is not None
    ]


def flowing(result: RunResult) -> list[dict[str, Any]]:
    """The runs of an ensemble that did not jam."""
    stuck = {r["key"] for r in jammed(result)}
    return [r for r in result.ok if r["key"] not in stuck]


def reference(ensembles: dict[str, RunResult]) -> RunResult | None:
    """What fig3's variants are held against: fig3 run for their 60 s (``fig3_60s``) where
    it ran, else fig3's 340 s runs; None without either. At equal durations a difference is
    the variant's, not the run length's."""
    return ensembles.get("fig3_60s") or ensembles.get("fig3")


def fig1_numbers(result: RunResult) -> dict[str, Any]:
    """Fig. 1: the discharge rate and the particles left over the ensemble."""
    rate = Estimate.of(result.values("analysis", "discharge_rate"))
    flowing_share = Estimate.of([bool(v) for v in result.values("analysis", "flowing_at_end")])
    steps = max((r["summary"]["steps"] for r in result.ok), default=0)
    return {
        "seeds": [r["seed"] for r in result.ok],
        "duration_s": seconds(result),
        "steps": steps,
        "discharge_rate": rate.mean,
        "discharge_rate_sem": rate.sem,
        "discharge_rate_fit_err": Estimate.of(result.values("analysis", "discharge_rate_err")).mean,
        "left_at_100k": Estimate.of(result.values("summary", "particles_remaining_at_100000")).mean,
        "left_at_100k_sem": Estimate.of(
            result.values("summary", "particles_remaining_at_100000")
        ).sem,
        "left_at_140k": Estimate.of(result.values("summary", "particles_remaining")).mean,
        "left_at_140k_sem": Estimate.of(result.values("summary", "particles_remaining")).sem,
        "flowing_at_140k": sum(bool(v) for v in result.values("analysis", "flowing_at_end")),
        "flowing_share": flowing_share.mean,
        "flowing_share_sem": flowing_share.sem,
        "runs": len(result.ok),
    }


def spectrum_numbers(result: RunResult) -> dict[str, Any]:
    """Fig. 3: the low-band slope over the seeds that did not jam and whose band was wide
    enough; its error from the seed scatter and the band edges in quadrature (each part
    kept); the high band's slope beside the null model's."""
    runs = flowing(result)
    measured = [r for r in runs if r["analysis"].get("spectrum_slope") is not None]
    low = Estimate.of(result.values("analysis", "spectrum_slope", measured))
    band_err = Estimate.of(result.values("analysis", "spectrum_slope_band_err", measured)).mean
    fit_err = Estimate.of(result.values("analysis", "spectrum_slope_err", measured)).mean
    parts = [e for e in (low.sem, band_err) if e is not None]
    bands = [r["analysis"].get("spectrum_band_hz") for r in measured]
    highs = [r["analysis"].get("high_band_hz") for r in runs if r["analysis"].get("high_band_hz")]
    high = high_band(result, "high_band_slope", runs)
    null_high = high_band(result, "null_high_band_slope", runs)
    ratio = Estimate.of(result.values("analysis", "null_variance_ratio", runs))
    duration = Estimate.of(result.values("analysis", "spectrum_duration_s", runs)).mean
    whole = Estimate.of(result.values("analysis", "spectrum_slope_all_bins", runs))
    notes = {r["analysis"].get("spectrum_note") for r in runs} - {None}
    return {
        "seeds": [r["seed"] for r in runs],
        "jammed_seeds": [r["seed"] for r in jammed(result)],
        "run_s": seconds(result),
        "duration_s": duration,
        "measurable_seeds": [r["seed"] for r in measured],
        "low_band_hz": np.median(bands, axis=0).tolist() if bands else None,
        "low_band_bins": int(np.median(result.values("analysis", "spectrum_band_bins", measured)))
        if measured
        else None,
        "low_band_decades": Estimate.of(
            result.values("analysis", "spectrum_band_decades", measured)
        ).mean,
        "low_band_slope": low.mean,
        "low_band_slope_err": math.hypot(*parts) if parts and low.mean is not None else None,
        "low_band_slope_seed_sem": low.sem,
        "low_band_slope_band_err": band_err,
        "low_band_slope_fit_err": fit_err,
        "low_band_note": None if measured else "; ".join(sorted(notes)) or "no steady series",
        "high_band_hz": np.median(highs, axis=0).tolist() if highs else None,
        "high_band_slope": high.mean,
        "high_band_slope_err": high.sem,
        "null_high_band_slope": null_high.mean,
        "null_high_band_slope_err": null_high.sem,
        "null_variance_ratio": ratio.mean,
        "null_variance_ratio_sem": ratio.sem,
        "all_bins_slope": whole.mean,  # one line through every bin, as the paper fits
        "all_bins_slope_err": whole.sem,
    }


def _study_rows(folder: Path) -> list[dict[str, Any]]:
    from ..study.beverloo import ok_rows

    return ok_rows(folder)[0]


def _fit_numbers(fits: dict[str, Any]) -> dict[str, Any]:
    """One Beverloo fit pair's numbers: the fixed fit's constants, the free fit's exponent,
    each fit's chi2/dof, errors scaled as ``analysis.fits.error_scale`` says."""
    fixed, free = fits.get("fixed", {}), fits.get("free", {})
    return {
        "C": fixed.get("C"),
        "C_err": fixed.get("C_err"),
        "k": fixed.get("k"),
        "k_err": fixed.get("k_err"),
        "chi2_per_dof": fixed.get("chi2_per_dof"),
        "exponent_free": free.get("beta"),
        "exponent_free_err": free.get("beta_err"),
        "exponent_free_chi2_per_dof": free.get("chi2_per_dof"),
    }


def beverloo_numbers(folder: Path) -> dict[str, Any]:
    """The Beverloo fits of the outlet study (exponent fixed at 3/2, and free), and both
    without the smallest outlet."""
    from ..study.beverloo import write_fits

    path = write_fits(folder, "beverloo")
    if path is None:
        return {"note": "no outlet grid with discharge rates"}
    fit = json.loads(path.read_text("utf-8"))[0]
    if not fit["outlet"]:
        return {"note": "no run gave a steady discharge rate"}
    seeds = sorted({r["seed"] for r in _study_rows(folder)})
    rest = fit.get("without_smallest", {})
    return {
        "seeds": seeds,
        "outlets": fit["outlet"],
        "rate_seeds": fit.get("rate_seeds"),
        **_fit_numbers(fit),
        "without_smallest": {"dropped_outlet": rest.get("dropped_outlet"), **_fit_numbers(rest)},
    }


def claim_numbers(done: Reproduction) -> dict[str, Any]:
    """The ``claims`` section of ``results.json``."""
    out: dict[str, Any] = {}
    if "fig1" in done.ensembles:
        out["fig1"] = fig1_numbers(done.ensembles["fig1"])
    from .fig4 import fill_numbers
    from .patterns import pattern_numbers
    from .rotation import rotation_numbers  # they read this module's rules

    if (rotation := rotation_numbers(done)) is not None:
        out["rotation"] = rotation
    if "fig3" in done.ensembles:
        out["spectrum"] = spectrum_numbers(done.ensembles["fig3"])
    from .waves import waves_numbers

    if waves := waves_numbers(done):
        out["waves"] = waves
    if patterns := pattern_numbers(done):
        out["patterns"] = patterns
    if "unknowns" in done.studies:
        out["fig4"] = {"fill": fill_numbers(done.studies["unknowns"])}
    if "beverloo" in done.studies:
        out["beverloo"] = beverloo_numbers(done.studies["beverloo"])
    if "clogging" in done.studies:
        from ..study.clogging import write_clogging
        from .clogging import clogging_numbers

        write_clogging(done.studies["clogging"], "clogging")
        fig3 = done.ensembles.get("fig3")
        analyses = [r["analysis"] for r in fig3.ok] if fig3 is not None else None
        out["clogging"] = clogging_numbers(done.studies["clogging"], analyses)
    return out
