"""Discrete things that happen during a run, each with an id, a step and a time, and the
run's log of them."""

from __future__ import annotations

import hashlib
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

INSERTED = "inserted"
DISCHARGED = "discharged"
RUN_STARTED = "run_started"
RUN_ENDED = "run_ended"
RUN_STOPPED = "run_stopped"  # the run ended before its steps (Simulation.stop)
LIFECYCLE = (RUN_STARTED, RUN_ENDED)  # counted afresh by each segment of a resumed run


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


def _ids(ids: np.ndarray | None) -> np.ndarray:
    return np.empty(0, np.int64) if ids is None else np.asarray(ids, np.int64)


class EventLog:
    """The run's events: the next id, the counts by type (particles for insertions and
    discharges, events for the rest), and ``digest``, a sha256 chained over the step and ids
    of every insertion and discharge, which ``state_sha256`` covers.

    ``deliver`` hands each event to the run's plugins, one event at a time and in the order
    of emission (of ids): an event emitted while another is being delivered (a controller
    answering a discharge) is counted and logged at once but waits in the queue until that
    delivery has finished, so that every plugin, and the record, sees event k before k + 1."""

    def __init__(self, deliver: Callable[[Event], None]) -> None:
        self.next_id = 0
        self.counts: Counter[str] = Counter()
        self.digest = hashlib.sha256().hexdigest()
        self._deliver = deliver
        self._queue: deque[Event] = deque()
        self._delivering = False

    def emit(
        self, kind: str, step: int, t: float, ids: np.ndarray | None, data: dict[str, Any]
    ) -> Event:
        """An event of the run, counted, logged and delivered."""
        event = Event(self.next_id, kind, step, t, _ids(ids), data)
        self.next_id += 1
        self.counts[kind] += len(event.ids) if len(event.ids) else 1
        if kind in (INSERTED, DISCHARGED):
            link = f"{self.digest} {kind} {step} ".encode() + event.ids.tobytes()
            self.digest = hashlib.sha256(link).hexdigest()
        self._post(event)
        return event

    def note(self, kind: str, step: int, t: float, data: dict[str, Any]) -> Event:
        """An event about the run rather than of it (a checkpoint written): delivered like
        any other but without an id or a count, so recording a run changes none of its own."""
        event = Event(None, kind, step, t, _ids(None), data)
        self._post(event)
        return event

    def _post(self, event: Event) -> None:
        """Deliver ``event`` now, or after the delivery in progress and what waits before it."""
        self._queue.append(event)
        if self._delivering:
            return
        self._delivering = True
        try:
            while self._queue:
                self._deliver(self._queue.popleft())
        except BaseException:
            self._queue.clear()  # the run is failing: what waited is not delivered
            raise
        finally:
            self._delivering = False

    def checkpoint_state(self) -> dict[str, Any]:
        """The counters and the digest, as JSON-able fields."""
        return {"counts": dict(self.counts), "next_id": self.next_id, "digest": self.digest}

    def restore_state(self, saved: dict[str, Any]) -> None:
        """Inverse of ``checkpoint_state``; the run's start and end are counted afresh."""
        self.counts.update({k: v for k, v in saved["counts"].items() if k not in LIFECYCLE})
        self.next_id = int(saved["next_id"])
        self.digest = str(saved["digest"])
