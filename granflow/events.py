"""Discrete things that happen during a run, each with an id, a step and a time."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

INSERTED = "inserted"
DISCHARGED = "discharged"
RUN_STARTED = "run_started"
RUN_ENDED = "run_ended"
RUN_STOPPED = "run_stopped"  # the run ended before its steps (Simulation.stop)


@dataclass(frozen=True)
class Event:
    """One event: ``type`` names it, ``ids`` are the particle ids it concerns. ``id`` numbers
    the run's own events in order; a note about the run (a checkpoint written) has None."""

    id: int | None
    type: str
    step: int
    t: float
    ids: np.ndarray = field(default_factory=lambda: np.empty(0, np.int64))
    data: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready form of the event."""
        return {
            "id": self.id,
            "type": self.type,
            "step": self.step,
            "t": self.t,
            "ids": self.ids.tolist(),
            **self.data,
        }
