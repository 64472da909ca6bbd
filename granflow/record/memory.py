"""An in-memory record: an observer that keeps frames, events, statistics, the line walls'
history and published measurements, read through the same ``Record`` protocol as a
recorded MCAP file (``reader``)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from ..events import Event
from ..interfaces import Observer
from ..triggers import Periodic
from .capture import frame_of, line_walls_key, line_walls_of, run_info_of, statistics_of
from .model import Frame, RunInfo, Statistics


class MemoryRecord(Observer):
    """Keeps a frame and the statistics every ``every`` steps, every event, and the line
    walls whenever they change."""

    def __init__(self, every: int = 100, run_id: str | None = None) -> None:
        self.trigger = Periodic(int(every))
        self._frames: list[Frame] = []
        self._stats: list[Statistics] = []
        self._events: list[dict[str, Any]] = []
        self._segments: list[tuple[int, np.ndarray]] = []
        self._segments_seen: tuple[tuple[str, int], ...] = ()
        self.published: dict[str, list[dict[str, Any]]] = {}
        self.run_id = run_id or f"memory-{id(self):x}"
        self._info: RunInfo | None = None

    @property
    def info(self) -> RunInfo:
        """The run's id, version, units, scene and walls, as at its start."""
        if self._info is None:
            raise RuntimeError("the memory record holds nothing before its run starts")
        return self._info

    def start(self, simulation: Any) -> None:
        self._info = run_info_of(simulation, self.run_id)
        self._keep_segments(simulation)

    def observe(self, simulation: Any) -> None:
        self._frames.append(frame_of(simulation))
        self._stats.append(statistics_of(simulation))

    def on_event(self, simulation: Any, event: Event) -> None:
        self._events.append(event.to_dict())
        if line_walls_key(simulation) != self._segments_seen:
            self._keep_segments(simulation)

    def on_publish(self, simulation: Any, topic: str, values: dict[str, Any]) -> None:
        self.published.setdefault(topic, []).append(
            {"step": simulation.step, "t": simulation.time, **values}
        )

    def _keep_segments(self, simulation: Any) -> None:
        self._segments.append((simulation.step, line_walls_of(simulation)))
        self._segments_seen = line_walls_key(simulation)

    def frames(self) -> Iterator[Frame]:
        """The frames in step order."""
        return iter(self._frames)

    def events(self) -> Iterator[dict[str, Any]]:
        """The events in order, as dicts (type, step, t, ids, ...)."""
        return iter(self._events)

    def statistics(self) -> Iterator[Statistics]:
        """The statistics in step order."""
        return iter(self._stats)

    def measurement_topics(self) -> list[str]:
        """The topics observers published on, sorted."""
        return sorted(self.published)

    def measurements(self, topic: str) -> list[dict[str, Any]]:
        """What observers published on ``topic``."""
        return self.published.get(topic, [])

    def wall_segments(self) -> Iterator[tuple[int, np.ndarray]]:
        """(step, (S, 2) complex line walls) at the start and whenever the set changed."""
        return iter(self._segments)
