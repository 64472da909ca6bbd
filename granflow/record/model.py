"""Plain records shared by the writers, the readers and the analysis: no format in here,
and nothing that reads a running simulation. The ``of`` constructors and ``line_walls_of``
hand over to ``capture``, which does; the Rerun recorder calls them by these names."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Frame:
    """The particles in play at one step: ids, positions, velocities and diameters."""

    step: int
    t: float
    ids: np.ndarray
    pos: np.ndarray  # complex, x + iy
    vel: np.ndarray  # complex
    diam: np.ndarray

    @classmethod
    def of(cls, simulation: Any) -> Frame:
        """The current frame of a running simulation: ``capture.frame_of``."""
        from .capture import frame_of

        return frame_of(simulation)


@dataclass(frozen=True)
class Statistics:
    """Scalar statistics at one step (the ``/granflow/stats`` topic)."""

    step: int
    t: float
    values: dict[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, simulation: Any) -> Statistics:
        """The statistics of a running simulation now: ``capture.statistics_of``."""
        from .capture import statistics_of

        return statistics_of(simulation)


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

    @classmethod
    def of(cls, simulation: Any, run_id: str | None = None) -> RunInfo:
        """The run info of a running simulation: ``capture.run_info_of``."""
        from .capture import run_info_of

        return run_info_of(simulation, run_id)


def line_walls_of(simulation: Any) -> np.ndarray:
    """(S, 2) complex: the line walls a simulation has now: ``capture.line_walls_of``."""
    from .capture import line_walls_of as of

    return of(simulation)
