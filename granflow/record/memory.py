"""An in-memory record: an observer that keeps frames, events, statistics and published
measurements, readable through the same interface as a recorded MCAP file (``reader``)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from ..events import Event
from ..interfaces import Observer
from ..triggers import Periodic
from .capture import frame_of, run_info_of, statistics_of
from .model import Frame, RunInfo, Statistics


class MemoryRecord(Observer):
    """Keeps a frame and the statistics every ``every`` steps, and every event."""

    def __init__(self, every: int = 100, run_id: str | None = None) -> None:
        self.trigger = Periodic(int(every))
        self._frames: list[Frame] = []
        self._stats: list[Statistics] = []
        self._events: list[dict[str, Any]] = []
        self.published: dict[str, list[dict[str, Any]]] = {}
        self.run_id = run_id or f"memory-{id(self):x}"
        self.info: RunInfo | None = None

    def start(self, simulation: Any) -> None:
        self.info = run_info_of(simulation, self.run_id)

    def observe(self, simulation: Any) -> None:
        self._frames.append(frame_of(simulation))
        self._stats.append(statistics_of(simulation))

    def on_event(self, simulation: Any, event: Event) -> None:
        self._events.append(event.to_dict())

    def on_publish(self, simulation: Any, topic: str, values: dict[str, Any]) -> None:
        self.published.setdefault(topic, []).append(
            {"step": simulation.step, "t": simulation.time, **values}
        )

    def frames(self) -> Iterator[Frame]:
        """The frames in step order."""
        return iter(self._frames)

    def events(self) -> Iterator[dict[str, Any]]:
        """The events in order, as dicts (type, step, t, ids, ...)."""
        return iter(self._events)

    def statistics(self) -> Iterator[Statistics]:
        """The statistics in step order."""
        return iter(self._stats)

    def measurements(self, topic: str) -> list[dict[str, Any]]:
        """What observers published on ``topic``."""
        return self.published.get(topic, [])
