"""Sources and sinks: the hopper outlet (with an optional gate) and the refill of Fig. 3."""

from __future__ import annotations

import math
import warnings

import numpy as np

from granflow import Event, Simulation, Source
from granflow.errors import SceneError, require
from granflow.events import DISCHARGED
from granflow.geometry import place_random
from granflow.params import Param, array_of, declare, integer, non_negative_real, optional, real
from granflow.triggers import At, Periodic


class Outlet(Source):
    """Removes every particle that has fallen below y = ``below`` (one ``discharged`` event
    per check that finds any), checking every ``every`` steps. With ``opens_at`` > 0 (s) a
    line-wall gate closes the hopper's outlet at y = 0 until that time, then opens with an
    ``outlet_opened`` event."""

    @declare(
        below=Param(real, "particles below this height leave the run", "length"),
        every=Param(integer(low=1), "steps between checks"),
        opens_at=Param(
            non_negative_real, "time the gate across the outlet opens (0: no gate)", "s"
        ),
    )
    def __init__(self, below: float = -2.0, every: int = 10, opens_at: float = 0.0) -> None:
        self.below = below
        self.every = every
        self.opens_at = opens_at
        self.trigger = Periodic(self.every)
        self.gate_open = True

    def bind(self, simulation: Simulation) -> None:
        if self.opens_at <= 0:
            return
        hopper = simulation.system.hopper
        if hopper is None:
            raise SceneError("sources.outlet.opens_at", self.opens_at, "needs a [hopper]")
        half = 0.5 * hopper.outlet + 2.0 * simulation.scene.d0
        simulation.add_wall_segments("gate", -half, half, friction=True)
        self.gate_open = False
        self.open_step = max(1, round(self.opens_at / simulation.dt))
        opens = self.open_step * simulation.dt
        if not math.isclose(opens, self.opens_at, rel_tol=1e-9):
            warnings.warn(
                f"sources.outlet.opens_at = {self.opens_at!r} is not a whole number of steps: "
                f"the gate opens at step {self.open_step} (t = {opens:.6g} s)",
                RuntimeWarning,
                stacklevel=2,
            )
        self.trigger = Periodic(self.every) | At([self.open_step])

    def open(self, simulation: Simulation) -> None:
        """Remove the gate now (if it is still shut), with an ``outlet_opened`` event."""
        if not self.gate_open:
            simulation.remove_wall_segments("gate")
            self.gate_open = True
            simulation.emit("outlet_opened")

    def apply(self, simulation: Simulation) -> None:
        if not self.gate_open and simulation.step >= self.open_step:
            self.open(simulation)
        s = simulation.state
        fallen = np.flatnonzero((s.pos.imag < self.below) & s.alive)
        if len(fallen):
            simulation.discharge(fallen)

    def checkpoint_state(self) -> dict[str, bool]:
        return {"gate_open": self.gate_open}

    def restore_state(self, saved: dict[str, bool]) -> None:
        self.gate_open = bool(saved["gate_open"])


class Refill(Source):
    """Re-inserts as many particles as have been discharged, at rest at random
    non-overlapping places in a band near the top of the hopper (the paper's Fig. 3).
    Diameters are drawn afresh from the scene's distribution. Checks every ``every`` steps;
    particles that find no room wait for the next check. ``band`` = (y0, y1) defaults to the
    top tenth of the hopper."""

    @declare(
        every=Param(integer(low=1), "steps between refills"),
        band=Param(
            optional(array_of(real, length=2)),
            "heights [y0, y1] to insert between (default: the top tenth of the hopper)",
            "length",
        ),
    )
    def __init__(self, every: int = 100, band: list[float] | None = None) -> None:
        if band is not None:
            require(band[0] < band[1], "band", band, "must be [y0, y1] with y0 < y1")
        self.band = band
        self.trigger = Periodic(every)
        self.pending = 0
        self.inserted = 0

    def bind(self, simulation: Simulation) -> None:
        hopper = simulation.system.hopper
        if hopper is None:
            raise SceneError("sources.refill", {}, "needs a [hopper]")
        height = hopper.height
        y0, y1 = self.band if self.band is not None else (0.9 * height, height - 1.0)
        if y0 >= y1:
            raise SceneError(
                "sources.refill.band",
                None,
                f"the default band, from 0.9 of the hopper's height to 1 below its top "
                f"({y0:g} to {y1:g}), is empty at height {height:g}: give band = [y0, y1]",
            )
        self.box = hopper.box(y0, y1)
        wall_d = float(simulation.system.walls.disc_diam.max(initial=0.0))
        margin = simulation.scene.d0 * 1.5 + wall_d
        self.inside = hopper.interior(margin)

    def on_event(self, simulation: Simulation, event: Event) -> None:
        if event.type == DISCHARGED:
            self.pending += len(event.ids)

    def apply(self, simulation: Simulation) -> None:
        if self.pending == 0:
            return
        s = simulation.state
        live = s.alive
        existing = (
            np.concatenate((s.pos[live], s.pos_all[: s.n_walls])),
            np.concatenate((s.diam[live], s.diam_all[: s.n_walls])),
        )
        diam = simulation.system.draw_diameters(self.pending)
        pos, diam = place_random(
            simulation.system.rng,
            diam,
            self.box,
            self.inside,
            existing,
            max_rounds=10,
            require_all=False,
        )
        if len(pos):
            simulation.insert(pos, diam)
            self.pending -= len(pos)
            self.inserted += len(pos)

    def checkpoint_state(self) -> dict[str, int]:
        return {"pending": self.pending, "inserted": self.inserted}

    def restore_state(self, saved: dict[str, int]) -> None:
        self.pending = int(saved["pending"])
        self.inserted = int(saved["inserted"])
