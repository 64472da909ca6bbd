"""Stagnant zones: particles that stay for good (the paper's Fig. 4)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..record.model import Frame


def stagnant_ids(frames: Sequence[Frame], window: float, tolerance: float = 0.1) -> np.ndarray:
    """Ids of the particles of the last frame that moved less than ``tolerance`` (d0) over
    the last ``window`` seconds; empty if the record is shorter than the window."""
    if not frames:
        return np.empty(0, np.int64)
    last = frames[-1]
    earlier = [f for f in frames if f.t <= last.t - window]
    if not earlier:
        return np.empty(0, np.int64)
    ref = earlier[-1]
    common, i_last, i_ref = np.intersect1d(last.ids, ref.ids, return_indices=True)
    moved = np.abs(last.pos[i_last] - ref.pos[i_ref])
    stayed: np.ndarray = common[moved < tolerance]
    return stayed
