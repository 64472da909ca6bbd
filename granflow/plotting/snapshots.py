"""A run's snapshots side by side (``granflow plot``), from ``snapshots.npz``; given the
snapshots of an ensemble of the same scene, each panel also says what the ensemble gives."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..ensemble import Estimate, seed_list
from ..errors import SceneError
from ..inputs import read_npz
from .base import hopper_panel, pyplot


def read_snapshots(run_dir: Path) -> dict[str, np.ndarray]:
    """The arrays of ``run_dir/snapshots.npz``, each frame's included; a SceneError naming
    the folder or the file where they are not there."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        why = "is a file, not a run folder" if run_dir.exists() else "no such folder"
        raise SceneError("DIR", str(run_dir), why)
    source = run_dir / "snapshots.npz"
    if not source.exists():
        why = "no such file (the scene needs [observers.snapshots])"
        raise SceneError("snapshots", str(source), why)
    data = read_npz(source, "snapshots")
    frames = [
        f"{kind}_{k}" for k in range(np.size(data.get("steps", ()))) for kind in ("pos", "diam")
    ]
    missing = [name for name in ("steps", "wall_pos", "wall_diam", *frames) if name not in data]
    if missing:
        raise SceneError("snapshots", str(source), f"holds no {missing[0]!r} array")
    return data


def ensemble_counts(runs: Sequence[Path], steps: np.ndarray) -> tuple[list[Estimate], str]:
    """The particles in each frame over the runs, as estimates, and the runs' seeds; every
    run must have kept the frames at ``steps``."""
    counts, seeds = [], []
    for run in runs:
        data = read_snapshots(run)
        if not np.array_equal(data["steps"], steps):
            raise SceneError(
                "DIR",
                str(run),
                f"kept its snapshots at steps {data['steps'].tolist()}, not "
                f"{steps.tolist()}: an ensemble's runs share their steps",
            )
        counts.append([len(data[f"pos_{k}"]) for k in range(len(steps))])
        if "seed" in data:
            seeds.append(int(data["seed"]))
    per_frame = [Estimate.of([c[k] for c in counts]) for k in range(len(steps))]
    named = f"seeds {seed_list(seeds)}" if len(seeds) == len(runs) else f"{len(runs)} runs"
    return per_frame, named


def snapshot_figure(run_dir: Path, out: Path | None = None, ensemble: Sequence[Path] = ()) -> Path:
    """Draw every frame of ``run_dir/snapshots.npz`` side by side (the paper's Fig. 1),
    titled with the run's seed and platform; with ``ensemble`` (run folders of the same
    scene, ``run_dir`` among them or not), each panel gives the ensemble's mean count ±
    its seed standard error beside this run's."""
    data = read_snapshots(run_dir)
    steps = data["steps"]
    estimates, named = ensemble_counts(ensemble, steps) if ensemble else ([], "")
    plt = pyplot()
    wall_pos, wall_diam = data["wall_pos"], data["wall_diam"]
    fig, axes = plt.subplots(1, len(steps), figsize=(2.6 * len(steps), 5.6), squeeze=False)
    x_extent = np.abs(wall_pos.real).max(initial=10.0) + 1
    y_top = wall_pos.imag.max(initial=10.0) + 1
    for k, ax in enumerate(axes[0]):
        layers = [(data[f"pos_{k}"], data[f"diam_{k}"], "tab:orange")]
        count = len(data[f"pos_{k}"])
        title = f"{int(steps[k]):,} steps\n{count} particles"
        if estimates:
            title = f"{int(steps[k]):,} steps\nthis run: {count}\n{named}: {estimates[k].text(4)}"
        hopper_panel(ax, (wall_pos, wall_diam), layers, (x_extent, -8, y_top), title)
    if "seed" in data:
        fig.suptitle(
            f"{data['scene']}, seed {int(data['seed'])} ({data['platform']}): one realisation",
            fontsize=9,
        )
    fig.tight_layout()
    target = Path(out) if out is not None else Path(run_dir) / "snapshots.png"
    fig.savefig(target, dpi=110)
    plt.close(fig)
    return target
