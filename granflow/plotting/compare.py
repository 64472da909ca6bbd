"""``granflow compare``'s figure: error against cost for each case, one colour per model,
one marker per integrator, hollow in single precision, the Pareto front drawn through."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..io import atomic_write
from .base import pyplot

MARKERS = ("o", "s", "^", "D", "v", "P", "X")


def pareto_figure(table: list[dict[str, Any]], path: Path) -> None:
    """``path`` (PNG): a panel per case of error against µs per particle-step, log-log."""
    plt = pyplot()
    cases = list(dict.fromkeys(r["case"] for r in table))
    models = list(dict.fromkeys(r["model"] for r in table))
    integrators = list(dict.fromkeys(r["integrator"] for r in table))
    columns = min(3, len(cases)) or 1
    rows = math.ceil(len(cases) / columns) or 1
    fig, axes = plt.subplots(rows, columns, figsize=(5.0 * columns, 4.2 * rows), squeeze=False)
    for ax, case in zip(axes.flat, cases, strict=False):
        members = [r for r in table if r["case"] == case and _shown(r)]
        for r in members:
            colour = f"C{models.index(r['model']) % 10}"
            ax.loglog(
                1e6 * r["cost"],
                r["error"],
                MARKERS[integrators.index(r["integrator"]) % len(MARKERS)],
                color=colour,
                mfc=colour if r["dtype"] == "float64" else "none",
                ms=5,
            )
        front = sorted((r for r in members if r["front"]), key=lambda r: float(r["cost"]))
        ax.plot([1e6 * r["cost"] for r in front], [r["error"] for r in front], "k-", lw=0.8)
        ax.set_title(case)
        ax.set_xlabel("µs per particle-step")
        ax.set_ylabel("error against the converged run")
    for ax in list(axes.flat)[len(cases) :]:
        ax.axis("off")
    handles = [
        plt.Line2D([], [], color=f"C{k % 10}", marker="o", ls="", label=m)
        for k, m in enumerate(models)
    ] + [
        plt.Line2D([], [], color="0.3", marker=MARKERS[k % len(MARKERS)], ls="", label=i)
        for k, i in enumerate(integrators)
    ]
    handles.append(plt.Line2D([], [], color="k", lw=0.8, label="Pareto front"))
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 6), fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    atomic_write(path, lambda handle: fig.savefig(handle, format="png", dpi=110))
    plt.close(fig)


def _shown(row: dict[str, Any]) -> bool:
    """A point a log-log axis can draw: finite, positive cost and error."""
    return all(math.isfinite(row[k]) and row[k] > 0 for k in ("cost", "error"))
