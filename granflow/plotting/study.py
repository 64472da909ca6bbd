"""A study's plots: each metric against each grid key (seeds as points, means with
standard-error bars) and, for an outlet grid, the 2D Beverloo fits of ``beverloo.json``
(``beverloo.png``) and the clogging figures of ``clogging.json``. Needs matplotlib (the
``plot`` extra)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.beverloo import beverloo_law
from ..ensemble import Estimate
from ..errors import GranflowError, SceneError
from ..io import atomic_write
from ..study.beverloo import groups, ok_rows
from .base import pyplot
from .clogging import clogging_figures

SKIP = {"seed", "steps", "simulated_time", "task_time_s"}


def _metrics(rows: list[dict[str, Any]], columns: list[str]) -> list[str]:
    """Numeric columns that vary over the ok runs."""
    names = [n for n in rows[0] if n not in SKIP and n not in columns] if rows else []
    out = []
    for name in names:
        values = [r.get(name) for r in rows]
        numbers = [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)]
        finite = [v for v in numbers if math.isfinite(v)]
        if finite and len(numbers) == len([v for v in values if v is not None]):
            if max(finite) > min(finite):
                out.append(name)
    return out


def _positions(values: list[Any]) -> tuple[dict[Any, float], list[str] | None]:
    """x of each grid value: itself when numeric, else its index with tick labels."""
    distinct = list(dict.fromkeys(values))
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in distinct):
        return {v: float(v) for v in distinct}, None
    return {v: float(k) for k, v in enumerate(distinct)}, [str(v) for v in distinct]


def _ensemble(ax: Any, seeds: list[int], values: list[Any]) -> None:
    """Each seed's value, and the mean with its standard error as a band."""
    estimate = Estimate.of(values)
    ax.plot(seeds, [math.nan if v is None else v for v in values], "o", color="C0")
    if estimate.mean is not None:
        ax.axhline(estimate.mean, color="C1")
    if estimate.mean is not None and estimate.sem is not None:
        low, high = estimate.mean - estimate.sem, estimate.mean + estimate.sem
        ax.axhspan(low, high, color="C1", alpha=0.25)
    ax.set_title(f"{estimate.text(4)} (n = {estimate.n})", fontsize=8)


def _grid_points(ax: Any, x: list[float], y: list[Any], colour: str, label: str) -> None:
    """Each run as a faint point, each grid point's mean with its standard-error bar."""
    ax.plot(x, [math.nan if v is None else v for v in y], ".", color=colour, alpha=0.4)
    points = sorted(set(x))
    stats = [Estimate.of([v for xv, v in zip(x, y, strict=True) if xv == p]) for p in points]
    means, errors = zip(*(s.floats() for s in stats), strict=True) if stats else ((), ())
    ax.errorbar(points, means, yerr=errors, fmt="o-", color=colour, capsize=3, label=label or None)


def _figure(rows: list[dict[str, Any]], column: str, columns: list[str], path: Path) -> Path:
    plt = pyplot()
    metrics = _metrics(rows, columns)
    ncols = min(3, max(1, len(metrics)))
    nrows = max(1, math.ceil(len(metrics) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.2 * nrows), squeeze=False)
    xs, ticks = _positions([r[column] for r in rows])
    others = [c for c in columns if c != column]
    for ax, metric in zip(axes.flat, metrics, strict=False):
        if column == "seed":  # an ensemble without a grid: the seeds and their mean
            _ensemble(ax, [r["seed"] for r in rows], [r.get(metric) for r in rows])
        else:
            for k, (label, members) in enumerate(groups(rows, others).items()):
                x = [xs[r[column]] for r in members]
                _grid_points(ax, x, [r.get(metric) for r in members], f"C{k % 10}", label)
        ax.set_xlabel(column)
        ax.set_ylabel(metric)
        if ticks is not None:
            ax.set_xticks(range(len(ticks)), ticks, rotation=30, fontsize=7)
    for ax in list(axes.flat)[len(metrics) :]:
        ax.set_visible(False)
    if others and metrics and axes.flat[0].get_legend_handles_labels()[1]:
        axes.flat[0].legend(fontsize=6)
    fig.suptitle(f"seeds as points, mean ± standard error over seeds ({len(rows)} runs)")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    atomic_write(path, lambda handle: fig.savefig(handle, format="png", dpi=110))
    plt.close(fig)
    return path


def _law(D: np.ndarray, fit: dict[str, float], entry: dict[str, Any]) -> np.ndarray:
    """A fit of ``beverloo.json`` at outlets D: exponent 3/2, or the fitted one."""
    rho, g = entry["rho_per_d0_squared"], entry["g"]
    return beverloo_law(D, fit["C"], fit["k"], rho, g, beta=fit.get("beta", 1.5))


def _beverloo_figure(fits: list[dict[str, Any]], path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for k, entry in enumerate(fits):
        colour = f"C{k % 10}"
        D, W = np.array(entry["outlet"]), np.array(entry["rate_mean"])
        sem = [math.nan if e is None else e for e in entry["rate_sem"]]  # one seed: none
        ax.errorbar(D, W, yerr=sem, fmt="o", color=colour, capsize=3)
        grid = np.linspace(0.8 * D.min(), D.max(), 200) if len(D) else D
        fixed, free = entry.get("fixed", {}), entry.get("free", {})
        if "C" in fixed:
            label = (
                f"C = {fixed['C']:.3f} ± {fixed['C_err']:.3f}, k = {fixed['k']:.2f} ± "
                f"{fixed['k_err']:.2f}"
            )
            if "chi2_per_dof" in fixed:
                label += f", χ²/dof = {fixed['chi2_per_dof']:.1f}"
            ax.plot(grid, _law(grid, fixed, entry), "-", color=colour, label=label)
        if "beta" in free:
            label = f"exponent free: {free['beta']:.2f} ± {free['beta_err']:.2f}"
            ax.plot(grid, _law(grid, free, entry), "--", color=colour, label=label)
    ax.set_xlabel("outlet D (d0)")
    ax.set_ylabel("discharge rate W (particles/s)")
    ax.set_title("2D Beverloo: W = C ρ √g (D − k d)$^{3/2}$", fontsize=9)
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize=7)
    fig.tight_layout()
    atomic_write(path, lambda handle: fig.savefig(handle, format="png", dpi=110))
    plt.close(fig)
    return path


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", name)


def write_plots(folder: Path, missing_ok: bool = False) -> list[Path]:
    """Draw a study folder's plots from ``results.parquet``, ``sweep.json``,
    ``beverloo.json`` and ``clogging.json``; without matplotlib, nothing when
    ``missing_ok``, else a SceneError."""
    folder = Path(folder)
    rows, meta = ok_rows(folder, "--plot")
    try:
        pyplot()
    except GranflowError:
        if missing_ok:
            return []
        raise SceneError("--plot", str(folder), "needs matplotlib (the plot extra)") from None
    if not rows:
        return []
    columns = list(meta["columns"])
    varied = [c for c in columns if len({json.dumps(r.get(c)) for r in rows}) > 1]
    written = [
        _figure(rows, column, columns, folder / f"plot_{_safe(column)}.png")
        for column in (varied or ["seed"])
    ]
    fits = folder / "beverloo.json"
    if fits.is_file():
        written.append(
            _beverloo_figure(json.loads(fits.read_text("utf-8")), folder / "beverloo.png")
        )
    return written + clogging_figures(folder)
