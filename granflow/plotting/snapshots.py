"""A run's snapshots side by side (``granflow plot``), from ``snapshots.npz``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SceneError
from ..inputs import read_npz
from .base import hopper_panel, pyplot


def snapshot_figure(run_dir: Path, out: Path | None = None) -> Path:
    """Draw every frame of ``run_dir/snapshots.npz`` side by side (the paper's Fig. 1)."""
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
    steps = data["steps"]
    plt = pyplot()
    wall_pos, wall_diam = data["wall_pos"], data["wall_diam"]
    fig, axes = plt.subplots(1, len(steps), figsize=(2.6 * len(steps), 5.2), squeeze=False)
    x_extent = np.abs(wall_pos.real).max(initial=10.0) + 1
    y_top = wall_pos.imag.max(initial=10.0) + 1
    for k, ax in enumerate(axes[0]):
        layers = [(data[f"pos_{k}"], data[f"diam_{k}"], "tab:orange")]
        title = f"{int(steps[k]):,} steps\n{len(data[f'pos_{k}'])} particles"
        hopper_panel(ax, (wall_pos, wall_diam), layers, (x_extent, -8, y_top), title)
    fig.tight_layout()
    target = Path(out) if out is not None else run_dir / "snapshots.png"
    fig.savefig(target, dpi=110)
    plt.close(fig)
    return target
