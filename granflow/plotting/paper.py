"""The comparison figures of ``granflow reproduce`` (needs matplotlib)."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from .base import pyplot
from .snapshots import snapshot_figure

plt = pyplot()


class RunResult(Protocol):
    """What the figures read of a run of the paper (``granflow.paper.runs.RunResult``)."""

    run_dir: Path
    results: dict[str, Any]
    arrays: dict[str, np.ndarray]


COPIES = {  # run label, figure of its analysis -> name in the results folder
    ("fig1", "snapshots.png"): "fig1_snapshots.png",  # when the scene's own steps are missing
    ("fig2", "space_time_density.png"): "fig2_space_time_density.png",
    ("fig1", "space_time_density.png"): "fig1_space_time_density.png",
    ("fig3", "spectrum.png"): "fig3_spectrum.png",
    ("fig3", "probe_density.png"): "fig3_probe_density.png",
    ("fig4", "snapshots.png"): "fig4_stagnant.png",
    ("fig1", "outflow.png"): "fig1_outflow.png",
}


def _spectra(runs: dict[str, RunResult], labels: list[str], title: str, path: Path) -> bool:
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


def comparison_figures(runs: dict[str, RunResult], out_dir: Path) -> list[Path]:
    """Copy each run's key figure and draw the spectra side by side."""
    written = []
    for label in ("fig1", "fig4"):  # the scenes' own snapshot steps (Fig. 1: 0, 10k, 100k, 140k)
        run_folder = runs[label].run_dir.parent if label in runs else None
        if run_folder is not None and (run_folder / "snapshots.npz").is_file():
            written.append(snapshot_figure(run_folder, out_dir / f"{label}_snapshots.png"))
    for (label, name), target in COPIES.items():
        if target in {p.name for p in written}:
            continue
        if label in runs and (runs[label].run_dir / name).is_file():
            shutil.copyfile(runs[label].run_dir / name, out_dir / target)
            written.append(out_dir / target)
    compare = out_dir / "spectra_compare.png"
    if _spectra(
        runs,
        ["fig3", "fig3_no_friction", "fig3_smooth_walls", "fig3_frictionless_walls"],
        "rough frictional walls against the variants",
        compare,
    ):
        written.append(compare)
    dts = out_dir / "dt_spectra.png"
    if _spectra(runs, ["fig3_dt1e-4", "fig3", "fig3_dt4e-4"], "time step", dts):
        written.append(dts)
    return written
