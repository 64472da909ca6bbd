"""The run record: what a run keeps (frames, events, statistics, walls, scene, checkpoints)
and the formats that hold it (MCAP, the durable record; Rerun, for viewing).

The MCAP format: ``schema`` (topics, names, the point layout, the published Foxglove
schema), ``points`` (frames as ``foxglove.PointCloud`` messages), ``jsonable`` (JSON
cleaning), ``writer`` (the kill-safe writer), ``recovery`` (what a killed or damaged file
still holds) and ``reader`` (``read_record``); ``model`` holds the plain types they share.
The observer side, which reads a running simulation: ``capture`` and ``memory`` (a record
kept in memory).
"""

from .model import Frame, RunInfo, Statistics

__all__ = ["Frame", "RunInfo", "Statistics"]
