"""Controllers: what decides the course of a run from what it sees, by events and by ending
it; here the clogging of a hopper's outlet."""

from __future__ import annotations

from typing import Any

from granflow import Controller, Event, Simulation
from granflow.events import DISCHARGED
from granflow.params import Param, declare, integer, non_negative_real, positive_real
from granflow.triggers import Periodic


class ClogController(Controller):
    """Emits ``clog_started`` when no particle has left for ``quiet`` seconds while particles
    remain (after the first discharge, so the initial fall is not a clog), and ``clog_ended``
    when the flow resumes. With ``stop_after`` > 0 a clog that lasts that long is a jam and
    ends the run: a jammed hopper has nothing more to show. Checks every ``every`` steps."""

    @declare(
        quiet=Param(positive_real, "a clog: no particle has left for this long", "s"),
        every=Param(integer(low=1), "steps between checks"),
        stop_after=Param(non_negative_real, "end the run once clogged this long (0: never)", "s"),
    )
    def __init__(self, quiet: float = 0.5, every: int = 100, stop_after: float = 0.0) -> None:
        self.quiet = quiet
        self.stop_after = stop_after
        self.trigger = Periodic(every)
        self.last_discharge: float | None = None
        self.clogged = False
        self.clogs = 0

    def on_event(self, simulation: Simulation, event: Event) -> None:
        if event.type != DISCHARGED:
            return
        self.last_discharge = event.t
        if self.clogged:
            self.clogged = False
            simulation.emit("clog_ended")

    def control(self, simulation: Simulation) -> None:
        if self.last_discharge is None or simulation.state.n_alive == 0:
            return
        quiet_for = simulation.time - self.last_discharge
        if self.clogged:
            if 0 < self.stop_after <= quiet_for:
                simulation.stop(f"jammed: no particle has left for {self.stop_after:g} s")
        elif quiet_for >= self.quiet:
            self.clogged = True
            self.clogs += 1
            simulation.emit("clog_started", since=self.last_discharge)

    def checkpoint_state(self) -> dict[str, Any]:
        return {"last_discharge": self.last_discharge, "clogged": self.clogged, "clogs": self.clogs}

    def restore_state(self, saved: dict[str, Any]) -> None:
        self.last_discharge = saved["last_discharge"]
        self.clogged = bool(saved["clogged"])
        self.clogs = int(saved["clogs"])
