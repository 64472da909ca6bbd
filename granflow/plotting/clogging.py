"""A clogging study's figures from ``clogging.json`` and its runs: the avalanche sizes'
survival functions in semi-log, scaled by their means, the mean avalanche against the
outlet with both laws, and an arch that held a clog. Needs matplotlib (the ``plot``
extra)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.clog_laws import EXPONENTIAL, FORMS, POWER, mean_size
from ..analysis.clogging import survival
from ..inputs import read_npz
from ..io import atomic_write
from ..study.beverloo import OUTLET, groups, ok_rows
from ..study.clogging import pooled
from ..study.runner import ARRAYS, run_dir
from .base import draw_discs, pyplot


def _save(fig: Any, path: Path) -> Path:
    atomic_write(path, lambda handle: fig.savefig(handle, format="png", dpi=110))
    pyplot().close(fig)
    return path


def survival_figure(folder: Path, entries: list[dict[str, Any]], path: Path) -> Path:
    """Share of avalanches of size >= s against s / <s>, one panel per size distribution,
    with the exponential every outlet would follow if each passing particle clogged it
    with the same probability."""
    plt = pyplot()
    rows, meta = ok_rows(folder)
    others = [c for c in meta["columns"] if c != OUTLET]
    members = groups(rows, others)
    fig, axes = plt.subplots(1, len(entries), figsize=(5 * len(entries), 4), squeeze=False)
    for ax, entry in zip(axes[0], entries, strict=True):
        for k, D in enumerate(entry["outlets"]):
            sizes = pooled(folder, members[entry["group"]], D)["avalanche_size"]
            s, share = survival(sizes)
            label = f"D = {D:g}: <s> = {sizes.mean():.3g} (n = {len(sizes)})"
            ax.semilogy(s / sizes.mean(), share, "o-", ms=3, color=f"C{k % 10}", label=label)
        x = np.linspace(0.0, 4.0, 50)
        ax.semilogy(x, np.exp(-x), "k--", lw=1, label="exponential: exp(-s/<s>)")
        ax.set_xlabel("avalanche size over the mean, s / <s>")
        ax.set_ylabel("share of avalanches of size ≥ s")
        ax.set_title(entry["group"] or "all runs", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def mean_figure(entries: list[dict[str, Any]], path: Path) -> Path:
    """<s> against D with its standard errors, and both laws' fits, per distribution."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for k, entry in enumerate(entries):
        colour = f"C{k % 10}"
        D = np.array(entry["outlets"], float)
        sem = [math.nan if e is None else e for e in entry["mean_avalanche_sem"]]
        ax.errorbar(
            D,
            entry["mean_avalanche"],
            yerr=sem,
            fmt="o",
            color=colour,
            capsize=3,
            label=entry["group"] or "runs",
        )
        laws = entry["laws"]
        if "error" in laws or not len(D):
            continue
        grid = np.linspace(D.min(), D.max(), 200)
        for name, style in ((POWER, "-"), (EXPONENTIAL, "--")):
            law = laws[name]
            label = f"{FORMS[name]}: AIC {law['aic']:.1f}"
            ax.plot(
                grid, mean_size(name, law["params"], grid), style, color=colour, lw=1, label=label
            )
    ax.set_yscale("log")
    ax.set_xlabel("outlet D (d0)")
    ax.set_ylabel("mean avalanche <s> (particles)")
    ax.legend(fontsize=6)
    fig.tight_layout()
    return _save(fig, path)


def arch_figure(folder: Path, rows: list[dict[str, Any]], path: Path) -> Path | None:
    """The first run with a logged arch: the particles near the outlet, the arch's in red."""
    for r in sorted(rows, key=lambda r: (r[OUTLET], r["seed"])):
        file = run_dir(folder, r["key"]) / ARRAYS
        arrays = read_npz(file, "study") if file.is_file() else {}
        if "arch_ids" not in arrays:
            continue
        plt = pyplot()
        pos, diam, ids = arrays["arch_snap_pos"], arrays["arch_snap_diam"], arrays["arch_snap_ids"]
        D = float(r[OUTLET])
        near = pos.imag < 4 * D
        in_arch = np.isin(ids, arrays["arch_ids"])
        fig, ax = plt.subplots(figsize=(5, 4.5))
        draw_discs(ax, pos[near & ~in_arch], diam[near & ~in_arch], "0.75")
        draw_discs(ax, pos[near & in_arch], diam[near & in_arch], "tab:red")
        walls = arrays.get("walls_pos", np.empty(0, complex))
        wall_near = walls.imag < 4 * D
        if wall_near.any():
            draw_discs(ax, walls[wall_near], arrays["walls_diam"][wall_near], "k")
        ax.set_xlim(-2.5 * D, 2.5 * D)
        ax.set_ylim(-1.5, 4 * D)
        ax.set_aspect("equal")
        ax.set_title(
            f"an arch of {int(in_arch.sum())} at D = {D:g} (seed {r['seed']}, "
            f"t = {float(arrays['arch_snap_t']):.1f} s)",
            fontsize=9,
        )
        fig.tight_layout()
        return _save(fig, path)
    return None


def clogging_figures(folder: Path) -> list[Path]:
    """The three figures of a study folder with a ``clogging.json`` (none without one)."""
    folder = Path(folder)
    source = folder / "clogging.json"
    if not source.is_file():
        return []
    entries = json.loads(source.read_text("utf-8"))
    rows, _ = ok_rows(folder)
    written = [
        survival_figure(folder, entries, folder / "clogging_survival.png"),
        mean_figure(entries, folder / "clogging_mean.png"),
    ]
    arch = arch_figure(folder, rows, folder / "clogging_arch.png")
    return written + ([arch] if arch else [])
