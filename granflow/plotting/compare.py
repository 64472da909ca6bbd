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
    """``path`` (PNG): a panel per case of error against µs per particle-step, log-log; an
    error of exactly zero (the same numbers as the converged run's) is drawn at a tenth of
    the panel's smallest other error, marked 0."""
    from matplotlib.lines import Line2D

    plt = pyplot()
    cases = list(dict.fromkeys(r["case"] for r in table))
    models = list(dict.fromkeys(r["model"] for r in table))
    integrators = list(dict.fromkeys(r["integrator"] for r in table))
    columns = min(3, len(cases)) or 1
    rows = math.ceil(len(cases) / columns) or 1
    fig, axes = plt.subplots(rows, columns, figsize=(5.0 * columns, 4.2 * rows), squeeze=False)
    for ax, case in zip(axes.flat, cases, strict=False):
        members = [r for r in table if r["case"] == case and _shown(r)]
        positive = [r["error"] for r in members if r["error"] > 0]
        floor = 0.1 * min(positive) if positive else 1e-16
        for r in members:
            colour = f"C{models.index(r['model']) % 10}"
            ax.loglog(
                1e6 * r["cost"],
                max(r["error"], floor),
                MARKERS[integrators.index(r["integrator"]) % len(MARKERS)],
                color=colour,
                mfc=colour if r["dtype"] == "float64" else "none",
                ms=5,
            )
            if r["error"] == 0:
                ax.annotate(
                    "0", (1e6 * r["cost"], floor), xytext=(4, 2), textcoords="offset points"
                )
        front = sorted((r for r in members if r["front"]), key=lambda r: float(r["cost"]))
        x = [1e6 * r["cost"] for r in front]
        ax.plot(x, [max(r["error"], floor) for r in front], "k-", lw=0.8)
        ax.set_title(case)
        ax.set_xlabel("µs per particle-step")
        ax.set_ylabel("error against the converged run")
        _readable_ticks(ax)
    for ax in list(axes.flat)[len(cases) :]:
        ax.axis("off")
    handles = [
        Line2D([], [], color=f"C{k % 10}", marker="o", ls="", label=m) for k, m in enumerate(models)
    ]
    handles += [
        Line2D([], [], color="0.3", marker=MARKERS[k % len(MARKERS)], ls="", label=i)
        for k, i in enumerate(integrators)
    ]
    if any(r["dtype"] != "float64" for r in table):
        handles.append(Line2D([], [], color="0.3", marker="o", mfc="none", ls="", label="float32"))
    handles.append(Line2D([], [], color="k", lw=0.8, label="Pareto front"))
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 6), fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    atomic_write(path, lambda handle: fig.savefig(handle, format="png", dpi=110))
    plt.close(fig)


def _readable_ticks(ax: Any) -> None:
    """Log ticks at 1, 2 and 5 per decade in plain numbers, the minor ones unlabelled: a
    panel spanning less than a decade keeps its labels apart."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:.3g}"))
        axis.set_minor_formatter(NullFormatter())


def _shown(row: dict[str, Any]) -> bool:
    """A point a log-log axis can draw: finite cost and error, a positive cost."""
    return math.isfinite(row["cost"]) and row["cost"] > 0 and math.isfinite(row["error"])
