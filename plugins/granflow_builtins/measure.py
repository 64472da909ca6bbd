"""Observers that measure: the paper's local density along the axis."""

from __future__ import annotations

from typing import Any

import numpy as np

from granflow import Observer, Simulation
from granflow.analysis import BOX, AxisColumn, WindowMean
from granflow.errors import require
from granflow.io import atomic_write, save_npz
from granflow.params import Param, declare, integer, positive_real, text
from granflow.triggers import Periodic


class DensityProbe(Observer):
    """The paper's density: particle centres counted in boxes of side ``box`` along the
    hopper axis, averaged over ``n_avg`` steps (sampled every ``sample_every`` steps). The
    box centred ``probe_height`` above the outlet is the probe of Fig. 3; the column from the
    outlet up to ``top`` gives the space-time plot of Fig. 2. Each window's means are
    published on the ``density`` topic (so recorders keep them) and written to
    ``density.npz`` at the end."""

    @declare(
        box=Param(positive_real, "side of the counting boxes", "length"),
        n_avg=Param(integer(low=1, high=100_000), "steps averaged per window"),
        sample_every=Param(integer(low=1), "steps between samples (must divide n_avg)"),
        probe_height=Param(positive_real, "height of the probe box above the outlet", "length"),
        top=Param(positive_real, "top of the column of boxes", "length"),
        file=Param(text, "file name in the run's output folder"),
    )
    def __init__(
        self,
        box: float = BOX,
        n_avg: int = 100,
        sample_every: int = 1,
        probe_height: float = 6.0,
        top: float = 60.0,
        file: str = "density.npz",
    ) -> None:
        require(n_avg % sample_every == 0, "sample_every", sample_every, "must divide n_avg")
        require(top > probe_height > 0, "top", top, "must exceed probe_height > 0")
        column = AxisColumn(box, probe_height, top)
        self.grid = column.grid()
        self.probe_row = column.probe_row
        self.n_avg = n_avg
        self.sample_every = sample_every
        self.window = WindowMean(n_avg // sample_every)
        self.trigger = Periodic(sample_every)
        self.file = file
        self.steps: list[int] = []

    def observe(self, simulation: Simulation) -> None:
        mean = self.window.add(self.grid.counts(simulation.state.pos))  # parked ones are far
        if mean is not None:
            column = mean[:, 0]
            self.steps.append(simulation.step)
            simulation.publish(
                "density", {"axis": column.tolist(), "probe": float(column[self.probe_row])}
            )

    def checkpoint_state(self) -> dict[str, Any]:
        """The windows so far, the partial one included, and the steps they ended at."""
        window = self.window.checkpoint_state()
        return {"steps": list(self.steps), **{f"window.{k}": v for k, v in window.items()}}

    def restore_state(self, saved: dict[str, Any]) -> None:
        self.steps = [int(step) for step in saved["steps"]]
        prefix = "window."
        self.window.restore_state(
            {k[len(prefix) :]: v for k, v in saved.items() if k.startswith(prefix)}
        )

    @property
    def axis(self) -> np.ndarray:
        """Window means along the axis, (windows, boxes), lowest box first."""
        return self.window.means[:, :, 0] if len(self.steps) else np.empty((0, self.grid.ny))

    @property
    def probe(self) -> np.ndarray:
        """Window means in the probe box, (windows,)."""
        return self.axis[:, self.probe_row]

    def end(self, simulation: Simulation, summary: dict[str, Any]) -> None:
        if simulation.output_dir is None:
            return
        # a window ending at step s averages the samples of steps s - n_avg + 1 ... s
        centres = np.asarray(self.steps, float) - 0.5 * (self.n_avg - self.sample_every)
        arrays = {
            "t": centres * simulation.dt,
            "axis": self.axis,
            "probe": self.probe,
            "y": self.grid.y_centres,
            "box": np.array(self.grid.box),
            "n_avg": np.array(self.n_avg),
        }
        atomic_write(simulation.output_dir / self.file, lambda f: save_npz(f, arrays))
