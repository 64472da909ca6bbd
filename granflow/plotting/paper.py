"""The comparison figures of ``granflow reproduce`` (needs matplotlib)."""

from __future__ import annotations

import shutil
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ..analysis.spectrum import PAPER_SLOPE
from .base import pyplot
from .patterns import contrast_figure, fill_figure
from .snapshots import snapshot_figure

plt = pyplot()


class RunResult(Protocol):
    """What the figures read of an ensemble (``granflow.paper.runs.RunResult``): its
    representative run's folder, analysis and arrays, every run and the finished ones."""

    run_dir: Path
    results: dict[str, Any]
    arrays: dict[str, np.ndarray]
    runs: list[dict[str, Any]]

    @property
    def ok(self) -> list[dict[str, Any]]: ...

    def arrays_of(self, run: dict[str, Any]) -> dict[str, np.ndarray]: ...


class Reproduction(Protocol):
    """The ensembles and study folders of a reproduce (``granflow.paper.runs``)."""

    @property
    def ensembles(self) -> Mapping[str, RunResult]: ...

    @property
    def studies(self) -> Mapping[str, Path]: ...


STUDY_FIGURES = {  # a built-in study's figures copied to the results folder
    "beverloo": ("beverloo.png",),
    "clogging": ("clogging_survival.png", "clogging_mean.png", "clogging_arch.png"),
}
COPIES = {  # run label, figure of its analysis -> name in the results folder
    ("fig1", "snapshots.png"): "fig1_snapshots.png",  # when the scene's own steps are missing
    ("fig2", "space_time_density.png"): "fig2_space_time_density.png",
    ("fig1", "space_time_density.png"): "fig1_space_time_density.png",
    ("fig3", "spectrum.png"): "fig3_spectrum.png",
    ("fig3", "probe_density.png"): "fig3_probe_density.png",
    ("fig4", "snapshots.png"): "fig4_stagnant.png",
    ("fig1", "outflow.png"): "fig1_outflow.png",
    ("fig1_rotation", "outflow.png"): "fig1_rotation_outflow.png",
}


def _spectra(runs: Mapping[str, RunResult], labels: list[str], title: str, path: Path) -> bool:
    present = [label for label in labels if label in runs and "spectrum_f" in runs[label].arrays]
    if not present:
        return False
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for label in present:
        a = runs[label].arrays
        ax.loglog(a["spectrum_f"], a["spectrum_p"], lw=0.9, label=label)
    a = runs[present[0]].arrays
    if "null_f" in a:
        ax.loglog(
            a["null_f"],
            a["null_p"],
            lw=0.9,
            color="0.6",
            ls="--",
            label=f"shot-noise null ({present[0]})",
        )
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("power of the probe density")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def ensemble_spectrum(result: RunResult, numbers: dict[str, Any], path: Path) -> bool:
    """Every flowing seed's probe spectrum (thin), their mean in log power (thick), the
    shot-noise null of the first, the median fitted band, the transit frequency, Nyquist
    and the paper's slope."""
    seeds = set(numbers.get("seeds", []))
    spectra = [
        result.arrays_of(r) for r in result.runs if r["seed"] in seeds and r["status"] == "ok"
    ]
    spectra = [a for a in spectra if "spectrum_f" in a]
    if not spectra:
        return False
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    grid = spectra[0]["spectrum_f"]
    logs = [np.interp(grid, a["spectrum_f"], np.log10(a["spectrum_p"])) for a in spectra]
    if "null_f" in spectra[0]:
        null = spectra[0]
        ax.loglog(
            null["null_f"],
            null["null_p"],
            lw=0.6,
            color="tab:blue",
            alpha=0.6,
            label="shot-noise null (measured speeds)",
            zorder=1,
        )
    for a in spectra:
        ax.loglog(a["spectrum_f"], a["spectrum_p"], lw=0.5, color="0.7", zorder=2)
    mean = 10 ** np.mean(logs, axis=0)
    ax.loglog(
        grid, mean, lw=1.3, color="k", label=f"mean of {len(spectra)} seeds (log power)", zorder=3
    )
    band, slope = numbers.get("low_band_hz"), numbers.get("low_band_slope")
    if band:
        ax.axvspan(*band, color="tab:red", alpha=0.08, label="low band (median)")
        if slope is not None:
            inside = (grid >= band[0]) & (grid <= band[1])
            f = grid[inside]
            level = np.mean(np.log10(mean[inside]) - slope * np.log10(f))
            ax.loglog(
                f,
                10**level * f**slope,
                color="tab:red",
                lw=1.2,
                label=f"mean fitted slope {slope:.2f}",
                zorder=4,
            )
    high = numbers.get("high_band_hz")
    if high:
        ax.axvline(high[0], color="0.4", ls="--", lw=0.7)
        ax.text(high[0], mean.max() * 3, " transit", fontsize=7, rotation=90, va="top")
        # the paper's slope through the mean at the middle of the high band
        f = grid[grid >= high[0] / 10]
        mid = float(np.sqrt(high[0] * high[1]))
        anchor = float(np.interp(np.log10(mid), np.log10(grid), np.log10(mean)))
        ax.loglog(
            f,
            10**anchor * (f / mid) ** PAPER_SLOPE[0],
            "k:",
            lw=0.8,
            label=f"the paper's slope {PAPER_SLOPE[0]}",
        )
    ax.axvline(grid[-1], color="0.4", ls=":", lw=0.7)
    ax.text(grid[-1], mean.max() * 3, " Nyquist", fontsize=7, rotation=90, va="top", ha="right")
    top = max(mean.max(), spectra[0].get("null_p", mean).max())
    ax.set_ylim(mean.min() / 3, top * 5)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("power ((particles/box)² / Hz)")
    ax.set_title("probe density 6 d0 above the outlet, refilled (fig3)", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def waves_figure(theta: dict[str, Any], path: Path) -> bool:
    """The holes against the opening angle (the ``waves`` study): their median speed in the
    lab and against the material beside the material's and the kinematic-wave speed, and
    the shares moving up; each a mean over the seeds ± its standard error."""
    if not theta:
        return False
    angles = [float(t) for t in theta]
    fig, (left, right) = plt.subplots(1, 2, figsize=(8.5, 3.6))
    w = list(theta.values())

    def bars(ax: Any, key: str, label: str, **style: Any) -> None:
        err = [x.get(f"{key}_sem") or 0.0 for x in w]
        y = [np.nan if x.get(key) is None else x[key] for x in w]
        ax.errorbar(angles, y, yerr=err, capsize=3, label=label, **style)

    bars(left, "lab_speed", "holes, lab", fmt="o-")
    bars(left, "relative_speed", "holes, against the material", fmt="s-")
    bars(left, "material_speed", "material on the axis", fmt="^--", color="0.4")
    bars(left, "kinematic_speed", "kinematic wave dq/dρ", fmt="d:", color="0.6")
    left.axhline(0.0, color="0.5", lw=0.7)
    left.set_xlabel("opening angle θ (degrees)")
    left.set_ylabel("median speed (d0/s, > 0 upwards)")
    left.legend(fontsize=7)
    bars(right, "up_relative_share", "against the material", fmt="s-")
    bars(right, "up_lab_share", "in the lab", fmt="o-")
    right.axhline(0.5, color="0.5", lw=0.7, ls=":")
    right.set_ylim(-0.05, 1.05)
    right.set_xlabel("opening angle θ (degrees)")
    right.set_ylabel("share of holes moving up")
    right.legend(fontsize=7)
    fig.suptitle("holes in the axis density, mean over seeds ± standard error", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def comparison_figures(done: Reproduction, out_dir: Path, numbers: dict[str, Any]) -> list[Path]:
    """Copy each ensemble's representative figures and draw the comparisons: the spectra
    side by side, the ensemble spectrum, the waves against the angle, the Beverloo fit and
    the clogging figures."""
    runs = done.ensembles
    written = []
    for label in ("fig1", "fig4"):  # the scenes' own snapshot steps (Fig. 1: 0, 10k, 100k, 140k)
        if label in runs and (runs[label].run_dir / "snapshots.npz").is_file():
            path = out_dir / f"{label}_snapshots.png"
            result = runs[label]
            seeds = [result.run_dir.parent / r["key"] for r in result.ok]
            ensemble = [d for d in seeds if (d / "snapshots.npz").is_file()]
            written.append(snapshot_figure(result.run_dir, path, ensemble))
    for (label, name), target in COPIES.items():
        if target in {p.name for p in written}:
            continue
        if label in runs and (runs[label].run_dir / name).is_file():
            shutil.copyfile(runs[label].run_dir / name, out_dir / target)
            written.append(out_dir / target)
    figures: list[tuple[str, Callable[[Path], bool]]] = [
        (
            "spectra_compare.png",
            lambda p: _spectra(
                runs,
                ["fig3_60s", "fig3_no_friction", "fig3_smooth_walls", "fig3_frictionless_walls"],
                "rough frictional walls against the variants (first seed of each)",
                p,
            ),
        ),
        (
            "patterns_spectra.png",
            lambda p: _spectra(
                runs,
                ["fig3_60s", "fig3_equal_sizes", "fig3_large_outlet", "fig3_rotation"],
                "fig3 against equal sizes, D = 12 (60 s) and rotation (340 s), first seed of each",
                p,
            ),
        ),
        (
            "dt_spectra.png",
            lambda p: _spectra(
                runs,
                ["fig3_dt1e-4", "fig3_60s", "fig3_dt4e-4"],
                "time step (first seed of each, 60 s)",
                p,
            ),
        ),
        (
            "fig3_spectrum_ensemble.png",
            lambda p: (
                "fig3" in runs and ensemble_spectrum(runs["fig3"], numbers.get("spectrum", {}), p)
            ),
        ),
        ("waves_theta.png", lambda p: waves_figure(numbers.get("waves", {}).get("theta", {}), p)),
        (
            "contrast_theta.png",
            lambda p: contrast_figure(numbers.get("waves", {}).get("theta", {}), p),
        ),
        (
            "fig4_fill.png",
            lambda p: fill_figure(numbers.get("fig4", {}).get("fill", {}), p),
        ),
    ]
    for name, draw in figures:
        if draw(out_dir / name):
            written.append(out_dir / name)
    from .study import write_plots

    for study, names in STUDY_FIGURES.items():
        if study not in done.studies:
            continue
        for path in write_plots(done.studies[study], missing_ok=True):
            if path.name in names:
                shutil.copyfile(path, out_dir / path.name)
                written.append(out_dir / path.name)
    return written
