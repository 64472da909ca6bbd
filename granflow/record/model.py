"""Plain records shared by the writers, the readers and the analysis: no format in here,
and nothing that reads a running simulation (``capture`` does that)."""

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
