"""The claims on fig3's variants, each against fig3 itself run for as long
(``numbers.reference``) by the one rule (``verdict``): without static friction or with smooth
or frictionless walls (the probe's variance/mean lower, the walls' spectrum different), and
at other time steps (the same)."""

from __future__ import annotations

from typing import Any

from .numbers import flowing, high_band, reference, relative_variance, seconds, seeds_text
from .runs import Reproduction
from .verdict import Part, judge, verdict
from .verdict import fmt as _fmt


def friction_claims(done: Reproduction, add: Any) -> None:
    """Claims 3 and 4: without static friction, or with smooth or frictionless walls, the
    density is more homogeneous (a lower probe variance/mean than fig3's) and, for the walls,
    the spectrum differs (its high-band slope from fig3's)."""
    runs = done.ensembles
    base = reference(runs)
    if base is None:
        return
    base_var = relative_variance(base, flowing(base))
    base_high = high_band(base, "high_band_slope", flowing(base))
    for labels, claim, spectrum in (
        (
            ["fig3_no_friction"],
            "No static friction (μ = 0, γs ≪ γ): the outflow's density is homogeneous",
            False,
        ),
        (
            ["fig3_smooth_walls", "fig3_frictionless_walls"],
            "Smooth walls, or no wall friction: no density waves, a different spectrum",
            True,
        ),
    ):
        present = [x for x in labels if x in runs]
        if not present:
            continue
        texts: list[str] = []
        parts: list[Part] = []
        for label in present:
            r = runs[label]
            var = relative_variance(r, flowing(r))
            high = high_band(r, "high_band_slope", flowing(r))
            texts.append(
                f"{label} ({seeds_text(r, flowing(r))}, {seconds(r):.0f} s): probe variance/mean "
                f"{var.text()}, high-band slope {high.text()}"
            )
            parts.append(judge(f"{label} variance/mean", var, base_var, "lower"))
            if spectrum:
                parts.append(judge(f"{label} high-band slope", high, base_high, "different"))
        texts.append(
            f"with friction ({base.ensemble.label}, {seeds_text(base, flowing(base))}, "
            f"{seconds(base):.0f} s): {base_var.text()}, high-band slope {base_high.text()}"
        )
        add(
            claim,
            "; ".join(texts),
            verdict(parts),
            [*present, base.ensemble.label],
            "spectra_compare.png",
        )


def dt_claim(done: Reproduction, add: Any) -> None:
    """Claim 6: the spectrum does not change with dt below 5e-4 s: at each other dt the
    high-band slope and the probe's variance/mean are the same as at 2e-4 s over as long a
    run (``numbers.reference``)."""
    runs = done.ensembles
    base = reference(runs)
    present: list[str] = [x for x in ("fig3_dt1e-4", "fig3_dt4e-4") if x in runs]
    if base is None or not present:
        return
    present.insert(1 if "fig3_dt1e-4" in present else 0, base.ensemble.label)
    texts, parts = [], []
    base_high = high_band(base, "high_band_slope", flowing(base))
    base_var = relative_variance(base, flowing(base))
    for label in present:
        r = runs[label]
        high = high_band(r, "high_band_slope", flowing(r))
        var = relative_variance(r, flowing(r))
        dt = r.ok[0]["summary"]["dt"] if r.ok else None
        texts.append(
            f"dt = {_fmt(dt)} ({seeds_text(r, flowing(r))}, {seconds(r):.0f} s): high-band slope "
            f"{high.text()}, variance/mean {var.text()}"
        )
        if r is not base:
            parts.append(judge(f"dt = {_fmt(dt)} high-band slope", high, base_high))
            parts.append(judge(f"dt = {_fmt(dt)} variance/mean", var, base_var))
    add(
        "The spectrum does not change for dt < 5·10⁻⁴ s (velocity Verlet here)",
        "; ".join(texts),
        verdict(parts),
        present,
        "dt_spectra.png",
    )
