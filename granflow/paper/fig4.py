"""Fig. 4 as a claim row: the stagnant zones of the wide hopper, their cause the paper names
(static friction: the same fill with mu = 0) and the particles left against the fill (the
``unknowns`` study), whose curve shows what the scene's fill of 400 was chosen from."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..ensemble import Estimate
from .numbers import seconds, seeds_text
from .runs import Reproduction
from .verdict import judge, verdict
from .verdict import pm as _pm

PAPER_REMAINING = 314  # Fig. 4: particles left at theta = 150 degrees
QUOTE = f"Due to static friction, {PAPER_REMAINING} particles remain in the hopper"
FILL = "particles.count"


def fill_numbers(folder: Path) -> dict[str, Any]:
    """The particles left at each fill of the ``unknowns`` study, over its seeds."""
    from ..study.beverloo import ok_rows

    rows = ok_rows(folder)[0]
    fills = sorted({int(r[FILL]) for r in rows})
    left = [
        Estimate.of([r["particles_remaining"] for r in rows if int(r[FILL]) == n]) for n in fills
    ]
    return {
        "fill": fills,
        "remaining": [e.mean for e in left],
        "remaining_sem": [e.sem for e in left],
        "seeds": sorted({r["seed"] for r in rows}),
        "paper": PAPER_REMAINING,
    }


def fig4_claim(done: Reproduction, numbers: dict[str, Any], add: Callable[..., None]) -> None:
    """Stagnant particles with mu = 0.5 (above none) and with mu = 0 at the same fill
    (fewer): the paper's cause, each part by the table's rule."""
    runs = done.ensembles
    if "fig4" not in runs:
        return
    r = runs["fig4"]
    left = Estimate.of(r.values("summary", "particles_remaining"))
    stagnant = Estimate.of(r.values("analysis", "stagnant_particles"))
    parts = [judge("stagnant particles", stagnant, (0.0, 0.0), "higher")]
    texts = [
        f"{seeds_text(r)}, {seconds(r):.0f} s: {left.text()} of the 400 poured remain, "
        f"{stagnant.text()} of them stagnant over the last 2 s"
    ]
    if "fig4_no_friction" in runs:
        free = runs["fig4_no_friction"]
        free_stagnant = Estimate.of(free.values("analysis", "stagnant_particles"))
        parts.append(judge("stagnant with μ = 0 against μ = 0.5", free_stagnant, stagnant, "lower"))
        texts.append(
            f"with μ = 0 at the same fill ({seeds_text(free)}, {seconds(free):.0f} s): "
            f"{Estimate.of(free.values('summary', 'particles_remaining')).text()} remain, "
            f"{free_stagnant.text()} stagnant"
        )
    fill = numbers.get("fig4", {}).get("fill")
    if fill:
        curve = ", ".join(
            f"{n}: {_pm(m, e, 4)}"
            for n, m, e in zip(fill["fill"], fill["remaining"], fill["remaining_sem"], strict=True)
        )
        texts.append(f"left against the fill ({len(fill['seeds'])} seeds each): {curve}")
    texts.append(
        "the count is calibrated, not reproduced: the paper gives no fill, and the scene's 400 "
        f"was chosen from that curve so that about 310 remain, so matching {PAPER_REMAINING} "
        "only confirms that choice"
    )
    labels = ["fig4", "fig4_no_friction", "unknowns"]
    add(f'Fig. 4 (θ = 150°): "{QUOTE}"', "; ".join(texts), verdict(parts), labels, "fig4_fill.png")
