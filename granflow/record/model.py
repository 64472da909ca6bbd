"""Plain records shared by the writers, the readers and the analysis, and the ``Record``
protocol that a record read back and one kept in memory both follow: no format in here, and
nothing that reads a running simulation (``capture`` does that)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np


@dataclass(frozen=True)
class Frame:
    """The particles in play at one step: ids, positions, velocities and diameters, and
    their angular velocities in a run with rotation (None without)."""

    step: int
    t: float
    ids: np.ndarray
    pos: np.ndarray  # complex, x + iy
    vel: np.ndarray  # complex
    diam: np.ndarray
    omega: np.ndarray | None = None


@dataclass(frozen=True)
class Statistics:
    """Scalar statistics at one step (the ``/granflow/stats`` topic)."""

    step: int
    t: float
    values: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class RunInfo:
    """What identifies a run: its id, granflow's version, the units and the scene."""

    run_id: str
    version: str
    units: str
    scene: dict[str, Any]
    walls_pos: np.ndarray
    walls_diam: np.ndarray
    segments: np.ndarray  # (S, 2) complex: line walls present at the start (a, b)


class Record(Protocol):
    """A run's record, however it is kept: an MCAP file read back (``reader.RunRecord``) or
    a live run's (``memory.MemoryRecord``). What the analysis and the converter read."""

    info: RunInfo

    def frames(self) -> Iterator[Frame]:
        """The particle frames, in step order."""
        ...

    def events(self) -> Iterator[dict[str, Any]]:
        """The events in order, as dicts (``id, type, step, t, ids`` and their data)."""
        ...

    def statistics(self) -> Iterator[Statistics]:
        """The samples of the scalar statistics, in step order."""
        ...

    def measurement_topics(self) -> list[str]:
        """The topics observers published on, sorted."""
        ...

    def measurements(self, topic: str) -> list[dict[str, Any]]:
        """What observers published on ``topic``: dicts with ``step``, ``t`` and the values."""
        ...

    def wall_segments(self) -> Iterator[tuple[int, np.ndarray]]:
        """(step, (S, 2) complex line walls) at the start and whenever the set changed."""
        ...
