"""Built-in observers."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from granflow import Observer, Simulation
from granflow.bits import platform_key
from granflow.errors import SceneError, require
from granflow.io import atomic_write, save_npz
from granflow.params import Param, array_of, declare, integer, optional, text
from granflow.triggers import periodic_or_at


class Snapshots(Observer):
    """Keeps particle positions and diameters at the steps ``at`` (and/or every ``every``
    steps) and writes them to ``snapshots.npz`` in the run's output folder at the end."""

    @declare(
        at=Param(optional(array_of(integer(low=0))), "steps to keep"),
        every=Param(optional(integer(low=1)), "keep every this many steps"),
        file=Param(text, "file name in the run's output folder"),
    )
    def __init__(
        self, at: list[int] | None = None, every: int | None = None, file: str = "snapshots.npz"
    ) -> None:
        require(bool(at) or bool(every), "at", at, "give 'at' (steps) or 'every'")
        self.at, self.every = at or [], every
        self.trigger = periodic_or_at(every, at)
        self.file = file
        self.frames: list[dict[str, Any]] = []

    def bind(self, simulation: Simulation) -> None:
        """Refuse a list of steps that all lie past the scene's end (nothing would be kept),
        and name the ones that do when others lie within it: a run shortened with
        ``--steps`` keeps the snapshots it reaches."""
        end = simulation.scene.steps
        past = [step for step in self.at if step > end]
        if past and len(past) == len(self.at) and self.every is None:
            raise SceneError(
                "observers.snapshots.at",
                self.at,
                f"every step lies past the run's end (step {end})",
            )
        if past:
            warnings.warn(
                f"observers.snapshots.at: {', '.join(map(str, past))} lie past the run's end "
                f"(step {end}) and will not be kept",
                RuntimeWarning,
                stacklevel=2,
            )

    def start(self, simulation: Simulation) -> None:
        self.walls = (
            simulation.state.pos_all[: simulation.state.n_walls].copy(),
            simulation.state.diam_all[: simulation.state.n_walls].copy(),
        )

    def observe(self, simulation: Simulation) -> None:
        ids, pos, _, diam = simulation.state.live()
        self.frames.append(
            {"step": simulation.step, "t": simulation.time, "ids": ids, "pos": pos, "diam": diam}
        )

    def checkpoint_state(self) -> dict[str, Any]:
        """The frames kept so far: their steps and times, and each one's arrays."""
        state: dict[str, Any] = {
            "steps": [f["step"] for f in self.frames],
            "times": [f["t"] for f in self.frames],
        }
        for k, frame in enumerate(self.frames):
            state |= {f"{key}_{k}": frame[key] for key in ("ids", "pos", "diam")}
        return state

    def restore_state(self, saved: dict[str, Any]) -> None:
        self.frames = [
            {"step": int(step), "t": float(t)}
            | {key: saved[f"{key}_{k}"] for key in ("ids", "pos", "diam")}
            for k, (step, t) in enumerate(zip(saved["steps"], saved["times"], strict=True))
        ]

    def end(self, simulation: Simulation, summary: dict[str, Any]) -> None:
        if simulation.output_dir is None:
            return
        arrays: dict[str, np.ndarray] = {
            "scene": np.array(simulation.scene.name),  # which run this is, for the figure
            "seed": np.array(simulation.scene.seed),
            "platform": np.array(platform_key()),
            "steps": np.array([f["step"] for f in self.frames]),
            "times": np.array([f["t"] for f in self.frames]),
            "wall_pos": self.walls[0],
            "wall_diam": self.walls[1],
        }
        for k, frame in enumerate(self.frames):
            for key in ("ids", "pos", "diam"):
                arrays[f"{key}_{k}"] = frame[key]
        atomic_write(simulation.output_dir / self.file, lambda handle: save_npz(handle, arrays))
