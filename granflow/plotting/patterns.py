"""The figures of the paper's statements on how the patterns change (``reproduce``): the
contrast against the opening angle, and fig4's particles left against the fill."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .base import pyplot

plt = pyplot()


def _bars(ax: Any, x: list[float], rows: list[dict[str, Any]], key: str, **style: Any) -> None:
    y = [np.nan if r.get(key) is None else r[key] for r in rows]
    err = [r.get(f"{key}_sem") or 0.0 for r in rows]
    ax.errorbar(x, y, yerr=err, capsize=3, **style)


def contrast_figure(theta: dict[str, Any], path: Path) -> bool:
    """The patterns' contrast and the probe's variance/mean against the opening angle (the
    ``waves`` study), each a mean over the seeds ± its standard error."""
    rows = list(theta.values())
    if not rows or all(r.get("contrast") is None for r in rows):
        return False
    angles = [float(t) for t in theta]
    fig, (left, right) = plt.subplots(1, 2, figsize=(8.0, 3.4))
    _bars(left, angles, rows, "contrast", fmt="o-")
    left.set_ylabel("contrast (rms relative dip)")
    _bars(right, angles, rows, "variance_mean", fmt="s-", color="tab:orange")
    right.set_ylabel("probe variance / mean")
    for ax in (left, right):
        ax.set_xlabel("opening angle θ (degrees)")
    fig.suptitle("density patterns against the opening angle (fig1, steady window)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def fill_figure(fill: dict[str, Any], path: Path) -> bool:
    """fig4's particles left against the particles poured in (the ``unknowns`` study), with
    the paper's count (``paper``)."""
    if not fill or not fill.get("fill"):
        return False
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    x = fill["fill"]
    y = [np.nan if v is None else v for v in fill["remaining"]]
    err = [e or 0.0 for e in fill["remaining_sem"]]
    ax.errorbar(x, y, yerr=err, fmt="o-", capsize=3, label="left (mean ± seed error)")
    ax.plot(x, x, color="0.6", ls=":", lw=0.8, label="everything poured")
    ax.axhline(fill["paper"], color="tab:red", lw=0.8, ls="--", label=f"the paper: {fill['paper']}")
    ax.set_xlabel("particles poured in")
    ax.set_ylabel("particles left after 140,000 steps")
    ax.set_title(f"fig4 (θ = 150°), {len(fill['seeds'])} seeds a fill", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
