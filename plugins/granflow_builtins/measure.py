"""Observers that measure: the paper's local density along the axis."""

from __future__ import annotations

from typing import Any

import numpy as np

from granflow import Observer, Simulation
from granflow.analysis import BOX, AxisColumn, BoxGrid, WindowMean
from granflow.errors import require
from granflow.io import atomic_write, save_npz
from granflow.params import Param, declare, integer, positive_real, text
from granflow.triggers import Periodic

BATCH = 256  # samples counted together at most


class Samples:
    """Positions of some particles at consecutive samples, one after the other in a flat
    array (each sample may hold a different set), counted in boxes all in one pass."""

    def __init__(self) -> None:
        self._pos = np.empty(1024, np.complex128)
        self._ends: list[int] = []  # where each sample's positions end in ``_pos``
        self._end = 0  # the last of them (0 before the first)

    def __len__(self) -> int:
        return len(self._ends)

    def add(self, pos: np.ndarray, index: np.ndarray) -> int:
        """Keep ``pos[index]`` as the next sample; returns how many samples are kept."""
        start = self._end
        end = start + len(index)
        if end > len(self._pos):
            grown = np.empty(max(end, 2 * len(self._pos)), np.complex128)
            grown[:start] = self._pos[:start]
            self._pos = grown
        pos.take(index, out=self._pos[start:end], mode="clip")  # unbuffered: index is valid
        self._end = end
        self._ends.append(end)
        return len(self._ends)

    def take_counts(self, grid: BoxGrid) -> np.ndarray:
        """Centres per box of each sample, (samples, ny, nx); the samples are then let go."""
        ends = np.array(self._ends, np.intp)
        labels = np.repeat(np.arange(len(ends)), np.diff(ends, prepend=0))
        kept = self._pos[: ends[-1] if len(ends) else 0]
        counts: np.ndarray = grid.counts(kept, labels, len(ends))
        self._ends, self._end = [], 0
        return counts


class DensityProbe(Observer):
    """The paper's density: particle centres counted in boxes of side ``box`` along the
    hopper axis, averaged over ``n_avg`` steps (sampled every ``sample_every`` steps). The
    box centred ``probe_height`` above the outlet is the probe of Fig. 3; the column from the
    outlet up to ``top`` gives the space-time plot of Fig. 2. Each window's means are
    published on the ``density`` topic (so recorders keep them) and written to
    ``density.npz`` at the end.

    A sample copies the positions of the particles that can be in the boxes
    (``Engine.particles_near``, asked again when the lists change), and the copies are
    counted together at a window's end (or every ``BATCH`` samples, or when a checkpoint or
    the means are asked for): the same counts as binning every particle at every sample."""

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
        self._near = np.empty(0, np.intp)  # the particles that can be in the boxes
        self._near_key: tuple[int, int] | None = None  # the engine's lists they hold for
        self._samples = Samples()  # their positions at the samples not yet counted
        self._count_at = min(self.window.until_window_end(), BATCH)  # count at this many

    def observe(self, simulation: Simulation) -> None:
        engine = simulation.engine
        if engine.lists_key != self._near_key:
            self._near = engine.particles_near(*self.grid.bounds())
            self._near_key = engine.lists_key
        if self._samples.add(simulation.state.pos, self._near) == self._count_at:
            mean = self._count()
            if mean is not None:
                column = mean[:, 0]
                self.steps.append(simulation.step)
                simulation.publish(
                    "density", {"axis": column.tolist(), "probe": float(column[self.probe_row])}
                )

    def _count(self) -> np.ndarray | None:
        """Count the samples kept into the window; the mean of the window they end, if
        they end one."""
        mean = None
        if len(self._samples):
            means = self.window.extend(self._samples.take_counts(self.grid))
            mean = means[-1] if len(means) else None
        self._count_at = min(self.window.until_window_end(), BATCH)
        return mean

    def checkpoint_state(self) -> dict[str, Any]:
        """The windows so far, the partial one included, and the steps they ended at."""
        self._count()
        window = self.window.checkpoint_state()
        return {"steps": list(self.steps), **{f"window.{k}": v for k, v in window.items()}}

    def restore_state(self, saved: dict[str, Any]) -> None:
        self.steps = [int(step) for step in saved["steps"]]
        self._samples = Samples()
        prefix = "window."
        self.window.restore_state(
            {k[len(prefix) :]: v for k, v in saved.items() if k.startswith(prefix)}
        )
        self._count_at = min(self.window.until_window_end(), BATCH)

    @property
    def axis(self) -> np.ndarray:
        """Window means along the axis, (windows, boxes), lowest box first."""
        self._count()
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
