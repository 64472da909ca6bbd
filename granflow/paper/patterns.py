"""The paper's statements on how the density patterns change, each a claim row by the table's
one rule (``verdict``): with particles of equal size, with a larger outlet, against the
opening angle, and the smooth walls' spectrum curving upwards, as in runs that block.

The patterns are measured by their contrast (``holes.pattern_contrast``: the rms of the axis
density's relative dip over the bulk) and the probe's variance/mean; the spectrum by its
slope above the transit frequency, one line through every bin (the paper's fit) and its
curvature (``spectrum.loglog_curvature``). The variants of fig3 are held against fig3 run
for the same 60 s (``numbers.reference``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..ensemble import Estimate
from .numbers import flowing, high_band, jammed, reference, relative_variance, seconds
from .runs import Reproduction, RunResult
from .verdict import Expected, judge, verdict

EQUAL_QUOTE = (
    "When particles of equal size are taken we observed equally well developed density "
    "patterns and find roughly the same power law decay of the spectrum"
)
OUTLET_QUOTE = "The effect is reduced when the diameter D of the outlet becomes too large"
ANGLE_QUOTE = (
    "When the opening angle θ of the hopper is reduced the contrast in the patterns becomes "
    "more pronounced"
)
CURVED_QUOTE = (
    "When we consider smooth walls ... the power spectrum looks significantly different. It "
    "shows an upwards curved slope with increasing frequency which one also finds when "
    "configurations block during the outflow"
)
MEASURES = {  # name in the claims -> (what the table calls it, key of granflow analyze)
    "contrast": ("contrast", "pattern_contrast"),
    "high_band_slope": ("high-band slope", "high_band_slope"),
    "all_bins_slope": ("slope through every bin", "spectrum_slope_all_bins"),
    "curvature": ("log-log curvature", "spectrum_curvature"),
}
WORDS = {"variance_mean": "variance/mean"} | {name: words for name, (words, _) in MEASURES.items()}


def measure(result: RunResult, name: str, runs: list[dict[str, Any]]) -> Estimate:
    """One measure over ``runs`` of an ensemble: ``variance_mean`` (the probe's) or one of
    ``MEASURES`` (the high-band slope only where its band is wide enough)."""
    if name == "variance_mean":
        return relative_variance(result, runs)
    key = MEASURES[name][1]
    return (
        high_band(result, key, runs)
        if name == "high_band_slope"
        else Estimate.of(result.values("analysis", key, runs))
    )


def ensemble_numbers(result: RunResult, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Every measure of ``runs`` with its seed standard error, their seeds and duration."""
    out: dict[str, Any] = {"seeds": [r["seed"] for r in runs], "duration_s": seconds(result)}
    for name in ("variance_mean", *MEASURES):
        est = measure(result, name, runs)
        out[name], out[f"{name}_sem"] = est.mean, est.sem
    return out


def pattern_numbers(done: Reproduction) -> dict[str, Any]:
    """The ``patterns`` section of the claims: each ensemble these rows read, over its
    flowing runs (fig3's jammed runs apart, as ``fig3_jammed``)."""
    runs = done.ensembles
    out: dict[str, Any] = {}
    labels = ("fig3_60s", "fig3_equal_sizes", "fig3_large_outlet", "fig3_smooth_walls", "fig3")
    for label in labels:
        if label in runs:
            out[label] = ensemble_numbers(runs[label], flowing(runs[label]))
    if "fig3" in runs:
        out["fig3_jammed"] = ensemble_numbers(runs["fig3"], jammed(runs["fig3"]))
    return out


def _estimate(n: dict[str, Any], name: str) -> Estimate:
    return Estimate(n.get(name), n.get(f"{name}_sem"), len(n.get("seeds", [])))


def _text(label: str, n: dict[str, Any], names: tuple[str, ...]) -> str:
    values = ", ".join(f"{WORDS[name]} {_estimate(n, name).text()}" for name in names)
    return f"{label} ({len(n['seeds'])} seeds, {n['duration_s']:.0f} s): {values}"


def _compare(
    add: Callable[..., None],
    numbers: dict[str, Any],
    claim: str,
    label: str,
    base: str,
    expected: dict[str, Expected],
    figure: str,
) -> None:
    """A row comparing ensemble ``label`` with ``base`` on each measure of ``expected``."""
    if label not in numbers or base not in numbers:
        return
    n, b = numbers[label], numbers[base]
    names = tuple(expected)
    parts = [
        judge(f"{label} {WORDS[name]}", _estimate(n, name), _estimate(b, name), how)
        for name, how in expected.items()
    ]
    measured = f"{_text(label, n, names)}; {_text(base, b, names)}"
    add(claim, measured, verdict(parts), [label, base], figure)


def pattern_claims(done: Reproduction, numbers: dict[str, Any], add: Callable[..., None]) -> None:
    """The four rows: equal sizes, a large outlet, the angle, the smooth walls' curvature."""
    n = numbers.get("patterns", {})
    base = reference(done.ensembles)
    base_label = base.ensemble.label if base is not None else "fig3_60s"
    _compare(
        add,
        n,
        f'Equal sizes: "{EQUAL_QUOTE}"',
        "fig3_equal_sizes",
        base_label,
        {"contrast": "same", "high_band_slope": "same", "all_bins_slope": "same"},
        "patterns_spectra.png",
    )
    _compare(
        add,
        n,
        f'Outlet: "{OUTLET_QUOTE}" (D = 12 against 8 d0)',
        "fig3_large_outlet",
        base_label,
        {"contrast": "lower", "variance_mean": "lower"},
        "patterns_spectra.png",
    )
    angle_claim(numbers.get("waves", {}).get("theta", {}), add)
    curvature_claim(n, base_label, add)


def angle_claim(theta: dict[str, Any], add: Callable[..., None]) -> None:
    """Contrast and variance/mean at 10 degrees (Fig. 2) against 30 (Fig. 1): higher, as
    the paper says; every angle of the ``waves`` study in the text."""
    if "10" not in theta or "30" not in theta:
        return
    series = "; ".join(
        f"{t}°: contrast {_estimate(w, 'contrast').text()}, variance/mean "
        f"{_estimate(w, 'variance_mean').text()}"
        for t, w in theta.items()
    )
    first = theta["10"]
    parts = [
        judge(
            f"{what} at 10° against 30°",
            _estimate(theta["10"], name),
            _estimate(theta["30"], name),
            "higher",
        )
        for name, what in (("contrast", "contrast"), ("variance_mean", "variance/mean"))
    ]
    add(
        f'Angle: "{ANGLE_QUOTE}"',
        f"fig1 at each angle ({len(first['seeds'])} seeds, {first['duration_s']:.0f} s each, "
        f"the steady window): {series}",
        verdict(parts),
        ["waves"],
        "contrast_theta.png",
    )


def curvature_claim(n: dict[str, Any], base: str, add: Callable[..., None]) -> None:
    """The log-log curvature higher with smooth walls than with rough ones (60 s each), and
    higher in fig3's runs that jammed than in those that flowed (340 s)."""
    parts, texts = [], []
    for label, against, what in (
        ("fig3_smooth_walls", base, "smooth walls against rough"),
        ("fig3_jammed", "fig3", "runs that block against runs that flow"),
    ):
        if label in n and against in n:
            parts.append(
                judge(
                    what,
                    _estimate(n[label], "curvature"),
                    _estimate(n[against], "curvature"),
                    "higher",
                )
            )
            texts += [
                _text(label, n[label], ("curvature",)),
                _text(against, n[against], ("curvature",)),
            ]
    if parts:
        add(
            f'Smooth walls: "{CURVED_QUOTE}"',
            "; ".join(texts) + " (the quadratic term of log10 P in log10 f on [0.2, 12.5] Hz; "
            "> 0: curved upwards)",
            verdict(parts),
            ["fig3_smooth_walls", base, "fig3"],
            "spectra_compare.png",
        )
