"""The MCAP recorder: the run's durable record (frames, events, statistics, walls, the scene
and checkpoints) in one MCAP file; see ``granflow.record.schema`` for the layout."""

from __future__ import annotations

import contextlib
import json
import uuid
import weakref
from pathlib import Path
from typing import Any

import numpy as np

from granflow import Event, Recorder, Simulation
from granflow.errors import SceneError
from granflow.params import Param, declare, file_path, integer, one_of, optional, text
from granflow.record.capture import frame_of, line_walls_key, run_metadata, statistics_of
from granflow.record.jsonable import flat_metadata, to_json
from granflow.record.rates import OutflowRate
from granflow.record.schema import (
    ENCODINGS,
    METADATA_RUN,
    METADATA_SCENE,
    METADATA_SUMMARY,
    SCENE_ATTACHMENT,
)
from granflow.record.writer import RecordWriter
from granflow.triggers import Or, Periodic, Trigger

CHECKPOINT = "checkpoint"


def _periodic(every: int) -> Trigger | None:
    return Periodic(int(every)) if every else None


def _close_unfinished(writer: RecordWriter) -> None:
    """Finish the file of a run that ended without its end (an exception, an exit); a file
    the disk refuses stays cut short after its last whole record, still readable, since what
    ended the run has been, or will be, reported by it."""
    with contextlib.suppress(OSError):
        writer.close({"finished": "false"})


class McapRecorder(Recorder):
    """Records the run to ``output_dir / file`` (or to ``path``) as MCAP with zstd chunks.

    Particle frames every ``frames_every`` steps, statistics every ``stats_every`` steps and
    checkpoints every ``checkpoint_every`` steps (0 turns one off), each counted from step 0;
    every event and published measurement as it happens; the walls once, the scene; and at
    the end a final frame, statistics sample and checkpoint. Messages collect in chunks of
    about ``chunk_size`` bytes (uncompressed); a run killed at any moment loses at most the
    open chunk. ``frame_encoding`` is ``"protobuf"`` (what Rerun's MCAP import reads) or
    ``"json"`` (foxglove's JSON form, which Rerun keeps only as raw messages).

    A resumed run's recorder starts a new record and carries nothing from the checkpoint:
    its first frame and statistics are those of the resume step (``outflow_rate`` NaN, as at
    any record's first sample), and what follows is what the uninterrupted run records.
    """

    @declare(
        frames_every=Param(integer(low=0), "steps between particle frames (0: none)"),
        stats_every=Param(integer(low=0), "steps between statistics samples (0: none)"),
        checkpoint_every=Param(integer(low=0), "steps between checkpoints (0: none)"),
        file=Param(text, "file name in the run's output folder"),
        chunk_size=Param(integer(low=1024), "uncompressed bytes per chunk", "bytes"),
        path=Param(optional(file_path), "write here instead of the output folder"),
        frame_encoding=Param(one_of(*ENCODINGS), "how particle frames are encoded"),
        run_id=Param(optional(text), "the run's id (default: a new random one)"),
        parent_run_id=Param(optional(text), "the run this one continues"),
    )
    def __init__(
        self,
        frames_every: int = 100,
        stats_every: int = 100,
        checkpoint_every: int = 10000,
        file: str = "run.mcap",
        chunk_size: int = 1 << 20,
        path: str | Path | None = None,
        frame_encoding: str = "protobuf",
        run_id: str | None = None,
        parent_run_id: str | None = None,
    ) -> None:
        self.frames_every, self.stats_every = frames_every, stats_every
        self.checkpoint_every = checkpoint_every
        self.file, self.chunk_size, self.frame_encoding = file, chunk_size, frame_encoding
        self.path = None if path is None else Path(path)
        self.run_id = run_id or uuid.uuid4().hex
        self.parent_run_id = parent_run_id
        self._frames = _periodic(frames_every)
        self._stats = _periodic(stats_every)
        self._checkpoints = _periodic(checkpoint_every)
        parts = tuple(t for t in (self._frames, self._stats, self._checkpoints) if t is not None)
        self.trigger = None if not parts else parts[0] if len(parts) == 1 else Or(parts)
        self.writer: RecordWriter | None = None
        self._finalizer: weakref.finalize[[RecordWriter], McapRecorder] | None = None
        self._segments_seen: tuple[tuple[str, int], ...] = ()
        self._last: dict[str, int] = {}  # step of the latest frame / stats / checkpoint
        self._outflow = OutflowRate()  # the same rate the live Rerun recording logs
        self._checkpointing = False

    # -- the recorder's and the observer's hooks ---------------------------------------------
    def continues(self, parent_run_id: str) -> None:
        """Record ``parent_run_id`` as the run this one continues (``granflow.run`` metadata)."""
        self.parent_run_id = parent_run_id

    def start(self, simulation: Simulation) -> None:
        """Open the file; write the walls, the scene and the run's identity."""
        path = self.target(simulation)
        path.parent.mkdir(parents=True, exist_ok=True)
        writer = RecordWriter(path, self.chunk_size, self.frame_encoding)
        self.writer = writer
        # Finish the file even if the run ends without finish() (an exception, an exit).
        self._finalizer = weakref.finalize(self, _close_unfinished, writer)
        sim, s = simulation, simulation.state
        writer.write_walls(sim.step, sim.time, s.pos_all[: s.n_walls], s.diam_all[: s.n_walls])
        self._write_segments(sim)
        writer.flush()  # schemas, channels and walls are on disk from the start
        settings = {
            "frames_every": self.frames_every,
            "stats_every": self.stats_every,
            "checkpoint_every": self.checkpoint_every,
            "chunk_size": self.chunk_size,
            "frame_encoding": self.frame_encoding,
        }
        writer.write_metadata(
            METADATA_RUN, run_metadata(sim, self.run_id, settings, self.parent_run_id)
        )
        writer.write_metadata(METADATA_SCENE, flat_metadata(sim.scene.data))
        scene_json = json.dumps(sim.scene.data, indent=2, default=str).encode()
        writer.write_attachment(SCENE_ATTACHMENT, "application/json", sim.time, scene_json)

    def target(self, simulation: Simulation) -> Path:
        """Where the record goes: ``path``, else the run's output folder / ``file``."""
        if self.path is not None:
            return self.path
        if simulation.output_dir is None:
            raise SceneError(
                "output_dir",
                None,
                f"the MCAP recorder writes {self.file!r} into the run's output folder: "
                "give Simulation(..., output_dir=...) or the recorder a path",
            )
        return Path(simulation.output_dir) / self.file

    def observe(self, simulation: Simulation) -> None:
        """Write what is due at this step: a frame, statistics, a checkpoint."""
        step = simulation.step
        if self.writer is None or self.writer.closed:
            return
        if self._frames is not None and self._frames(step):
            self._write_frame(simulation)
        if self._stats is not None and self._stats(step):
            self._write_stats(simulation)
        if self._checkpoints is not None and self._checkpoints(step):
            self._write_checkpoint(simulation, emit=True)

    def on_event(self, simulation: Simulation, event: Event) -> None:
        """Record the event (and the line walls, if they changed)."""
        writer = self.writer
        if writer is None or writer.closed:
            return
        doc: dict[str, Any] = {
            "id": event.id,
            "type": event.type,
            "step": event.step,
            "t": event.t,
            "ids": np.asarray(event.ids).tolist(),
        }
        doc.update({k: v for k, v in event.data.items() if k not in doc})
        writer.write_event(doc)
        if line_walls_key(simulation) != self._segments_seen:
            self._write_segments(simulation)

    def on_publish(self, simulation: Simulation, topic: str, values: dict[str, Any]) -> None:
        """Record what an observer measured, on ``/granflow/measurements/TOPIC``."""
        writer = self.writer
        if writer is not None and not writer.closed:
            writer.write_measurement(topic, simulation.step, simulation.time, values)

    def end(self, simulation: Simulation, summary: dict[str, Any]) -> None:
        """Final frame, statistics and checkpoint, the summary; then close the file."""
        writer = self.writer
        if writer is None or writer.closed:
            return
        step = simulation.step
        if self._frames is not None and self._last.get("frame") != step:
            self._write_frame(simulation)
        if self._stats is not None and self._last.get("stats") != step:
            self._write_stats(simulation)
        if self._last.get(CHECKPOINT) != step:
            # The run has ended: the event is recorded, not dispatched to the other observers.
            self._write_checkpoint(simulation, emit=False)
        writer.write_metadata(
            METADATA_SUMMARY, {k: to_json(v).decode() for k, v in summary.items()}
        )
        self.close()

    def close(self) -> None:
        """Finish the file now (the run's end does this); further calls do nothing."""
        if self._finalizer is not None and self._finalizer.alive:
            self._finalizer.detach()
        if self.writer is not None:
            self.writer.close()

    # -- the parts ------------------------------------------------------------------------------
    def _write_frame(self, sim: Simulation) -> None:
        assert self.writer is not None
        self.writer.write_frame(frame_of(sim))
        self._last["frame"] = sim.step

    def _write_stats(self, sim: Simulation) -> None:
        assert self.writer is not None
        self.writer.write_statistics(self._outflow(statistics_of(sim)))
        self._last["stats"] = sim.step

    def _write_segments(self, sim: Simulation) -> None:
        assert self.writer is not None
        segments = sim.engine.line_walls
        self.writer.write_segments(sim.step, sim.time, segments)
        self._segments_seen = line_walls_key(sim)

    def _write_checkpoint(self, sim: Simulation, emit: bool) -> None:
        writer = self.writer
        if writer is None or self._checkpointing:  # an observer reacting to the event
            return
        self._checkpointing = True
        try:
            blob = sim.checkpoint()
            name = writer.write_checkpoint(sim.step, sim.time, blob)
            self._last[CHECKPOINT] = sim.step
            data = {"attachment": name, "size": len(blob)}
            if emit:
                sim.note(CHECKPOINT, **data)
            else:
                writer.write_event(
                    {"id": None, "type": CHECKPOINT, "step": sim.step, "t": sim.time, "ids": []}
                    | data
                )
            writer.flush(sync=True)  # the checkpoint's event is on disk with it
        finally:
            self._checkpointing = False
