"""fig1 as a user runs it against the engine alone, side by side in one process.

The variants: ``engine`` (no observers), ``density`` (the scene's density observer alone),
``recording`` (the MCAP and Rerun recorders alone, at their default intervals) and
``default`` (what ``granflow run fig1 --out DIR`` runs: density, snapshots and both
recorders, files written). They follow the same trajectory (observers change nothing), so
running them in lockstep rounds of the same steps, the order reversed at every round, lets
a shared machine's load fall on them alike. Each round is timed in wall seconds and in the
process's CPU seconds (``time.process_time``: what the run itself spent, the recorders'
background threads included, without the time it waited for a core).
"""

from __future__ import annotations

import statistics
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import granflow
from granflow import driver

VARIANTS = ("engine", "density", "recording", "default")
RECORDERS: dict[str, dict[str, object]] = {"mcap": {}, "rerun": {}}


def scene(variant: str, steps: int) -> granflow.Scene:
    """fig1 for ``steps`` steps with the observers of ``variant`` (the default run's
    recorders are added by ``build``, as ``granflow run`` adds them)."""
    base = granflow.load_scene("fig1", [f"scene.steps={steps}"])
    observers = dict(base.table("observers"))
    chosen = {
        "engine": {},
        "density": {"density": observers["density"]},
        "recording": RECORDERS,
        "default": observers,
    }[variant]
    return base.with_overrides(observers=chosen)


def build(variant: str, steps: int, folder: Path) -> granflow.Simulation:
    """The simulation of ``variant`` writing into ``folder`` (made here), as ``granflow
    run`` builds it."""
    folder.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():  # a short run ends before the scene's later snapshots
        warnings.simplefilter("ignore", RuntimeWarning)
        launch = driver.fresh(scene(variant, steps), folder, record=variant == "default")
    return launch.simulation


@dataclass
class Timings:
    """Seconds of each variant, round by round: wall and CPU."""

    wall: dict[str, list[float]] = field(default_factory=dict)
    cpu: dict[str, list[float]] = field(default_factory=dict)

    def ratios(self, baseline: str = "engine") -> dict[str, dict[str, float]]:
        """Per variant: the ratio of its total to the baseline's (wall and CPU), and the
        median over rounds of its round's CPU time over the baseline's."""
        out: dict[str, dict[str, float]] = {}
        for name in self.wall:
            per_round = [a / b for a, b in zip(self.cpu[name], self.cpu[baseline], strict=True)]
            out[name] = {
                "wall": sum(self.wall[name]) / sum(self.wall[baseline]),
                "cpu": sum(self.cpu[name]) / sum(self.cpu[baseline]),
                "cpu_median_round": statistics.median(per_round),
            }
        return out


def lockstep(sims: dict[str, granflow.Simulation], steps: int, chunk: int) -> Timings:
    """Run every simulation ``steps`` steps in rounds of ``chunk``, the order reversed at
    every round."""
    timings = Timings({k: [] for k in sims}, {k: [] for k in sims})
    order = list(sims)
    for _ in range(0, steps, chunk):
        for name in order:
            wall, cpu = time.perf_counter(), time.process_time()
            sims[name].run(chunk)
            timings.cpu[name].append(time.process_time() - cpu)
            timings.wall[name].append(time.perf_counter() - wall)
        order.reverse()
    return timings
