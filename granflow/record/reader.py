"""Reading a run record: what a granflow MCAP file holds, complete, cut short by a kill or
damaged in the middle (``recovery`` finds the intact records)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Message

from .model import Frame, RunInfo, Statistics
from .points import decode_point_cloud
from .recovery import (
    AttachmentRef,
    ChannelInfo,
    Recovery,
    Scan,
    attachment_data,
    chunk_records,
    read_exact,
    scan,
    step_of,
)
from .schema import (
    CHECKPOINT_MEDIA_TYPE,
    METADATA_RUN,
    METADATA_SUMMARY,
    TOPIC_EVENTS,
    TOPIC_MEASUREMENTS,
    TOPIC_PARTICLES,
    TOPIC_STATS,
    TOPIC_WALL_SEGMENTS,
    TOPIC_WALLS,
    checkpoint_step,
)


def _segments(doc: dict[str, Any]) -> np.ndarray:
    """(S, 2) complex: the line walls of a ``/granflow/wall_segments`` message."""
    segs = [[complex(*s["a"]), complex(*s["b"])] for s in doc["segments"]]
    return np.array(segs, np.complex128).reshape(-1, 2)


class RunRecord:
    """A granflow run record read from an MCAP file, complete, cut short or damaged.

    ``info`` identifies the run; ``frames``, ``events``, ``statistics`` and
    ``wall_segments`` iterate over what was recovered intact, in order; ``checkpoints``
    lists the intact checkpoint blobs; ``recovery`` says how much of the file was usable
    and what was damaged.
    """

    def __init__(self, path: Path, found: Scan, recovery: Recovery) -> None:
        self.path = Path(path)
        self._scan = found
        self.recovery = recovery
        self.metadata = found.metadata
        run = found.metadata.get(METADATA_RUN)
        if run is None:
            raise ValueError(
                f"{path}: no granflow run information recovered ({recovery.describe()})"
            )
        scene = json.loads(run["scene"])
        self.dt = float(scene["scene"]["dt"])
        walls_pos = np.empty(0, np.complex128)
        walls_diam = np.empty(0)
        if TOPIC_WALLS in found.first:
            message, channel = found.first[TOPIC_WALLS]
            points = decode_point_cloud(message.data, channel.encoding)
            walls_pos = points["x"] + 1j * points["y"]
            walls_diam = np.array(points["diameter"], float)
        segments = np.empty((0, 2), np.complex128)
        if TOPIC_WALL_SEGMENTS in found.first:
            segments = _segments(json.loads(found.first[TOPIC_WALL_SEGMENTS][0].data))
        self.info = RunInfo(
            run_id=run["run_id"],
            version=run["granflow_version"],
            units=run["units"],
            scene=scene,
            walls_pos=walls_pos,
            walls_diam=walls_diam,
            segments=segments,
        )

    @classmethod
    def open(cls, path: str | os.PathLike[str]) -> RunRecord:
        """Read the record at ``path``; a truncated or damaged file yields what it holds
        intact."""
        path = Path(path)
        return cls(path, *scan(path))

    @property
    def complete(self) -> bool:
        """Whether the writer finished the file (footer and summary present)."""
        return self.recovery.complete

    @property
    def summary(self) -> dict[str, Any] | None:
        """The run's summary, if the run ended cleanly."""
        values = self.metadata.get(METADATA_SUMMARY)
        return None if values is None else {k: json.loads(v) for k, v in values.items()}

    def __repr__(self) -> str:
        state = "complete" if self.recovery.intact else self.recovery.describe()
        return f"RunRecord({str(self.path)!r}, run {self.info.run_id}, {state})"

    # -- messages ---------------------------------------------------------------------------
    def _step(self, message: Message) -> int:
        return step_of(message.log_time, message.sequence, self.dt)

    def _messages(self, topic: str) -> Iterator[tuple[Message, ChannelInfo]]:
        channels = dict(self._scan.channels)
        with open(self.path, "rb") as handle:
            for offset, length in self._scan.chunks:
                for record in chunk_records(read_exact(handle, offset, length)):
                    if isinstance(record, Channel):
                        channels[record.id] = ChannelInfo(record.topic, record.message_encoding, "")
                    elif isinstance(record, Message):
                        channel = channels.get(record.channel_id)
                        if channel is not None and channel.topic == topic:
                            yield record, channel

    def frames(self) -> Iterator[Frame]:
        """The particle frames, in order."""
        for message, channel in self._messages(TOPIC_PARTICLES):
            points = decode_point_cloud(message.data, channel.encoding)
            step = self._step(message)
            yield Frame(
                step=step,
                t=step * self.dt,
                ids=points["id"].astype(np.int64),
                pos=points["x"] + 1j * points["y"],
                vel=points["vx"] + 1j * points["vy"],
                diam=np.array(points["diameter"], float),
                omega=np.array(points["omega"], float)
                if "omega" in (points.dtype.names or ())
                else None,
            )

    def events(self, types: str | tuple[str, ...] | None = None) -> Iterator[dict[str, Any]]:
        """The events as dicts (``id, type, step, t, ids`` and their data), optionally only
        those of the given type(s)."""
        wanted = (types,) if isinstance(types, str) else types
        for message, _ in self._messages(TOPIC_EVENTS):
            event = json.loads(message.data)
            if wanted is None or event["type"] in wanted:
                yield event

    def statistics(self) -> Iterator[Statistics]:
        """The samples of the scalar statistics (null values read as NaN)."""
        for message, _ in self._messages(TOPIC_STATS):
            doc = json.loads(message.data)
            step, t = int(doc.pop("step")), float(doc.pop("t"))
            values = {k: math.nan if v is None else float(v) for k, v in doc.items()}
            yield Statistics(step, t, values)

    def measurement_topics(self) -> list[str]:
        """The topics observers published on (``Simulation.publish``)."""
        names = {c.topic for c in self._scan.channels.values()}
        return sorted(
            n[len(TOPIC_MEASUREMENTS) :] for n in names if n.startswith(TOPIC_MEASUREMENTS)
        )

    def measurements(self, topic: str) -> list[dict[str, Any]]:
        """What observers published on ``topic``: dicts with ``step``, ``t`` and the values."""
        return [json.loads(m.data) for m, _ in self._messages(TOPIC_MEASUREMENTS + topic)]

    def wall_segments(self) -> Iterator[tuple[int, np.ndarray]]:
        """(step, (S, 2) complex array of line walls) whenever the set of line walls changed."""
        for message, _ in self._messages(TOPIC_WALL_SEGMENTS):
            doc = json.loads(message.data)
            yield int(doc["step"]), _segments(doc)

    # -- attachments ------------------------------------------------------------------------
    def attachment(self, name: str) -> bytes:
        """The data of the last attachment called ``name`` (CRC-checked)."""
        for ref in reversed(self._scan.attachments):
            if ref.name == name:
                return self._attachment_data(ref)
        raise KeyError(name)

    def _attachment_data(self, ref: AttachmentRef) -> bytes:
        with open(self.path, "rb") as handle:
            try:
                return attachment_data(handle, ref)
            except ValueError as exc:
                raise ValueError(f"{self.path}: {exc}") from None

    def _checkpoint_refs(self) -> list[tuple[int, AttachmentRef]]:
        refs = [
            (step, a)
            for a in self._scan.attachments
            if a.media_type == CHECKPOINT_MEDIA_TYPE
            and (step := checkpoint_step(a.name)) is not None
        ]
        return sorted(refs, key=lambda item: item[0])

    def checkpoint_steps(self) -> list[int]:
        """Steps of the intact checkpoints, without reading their blobs."""
        return [step for step, _ in self._checkpoint_refs()]

    def checkpoints(self) -> list[tuple[int, bytes]]:
        """(step, blob) of every intact checkpoint, by step."""
        return [(step, self._attachment_data(ref)) for step, ref in self._checkpoint_refs()]

    def last_checkpoint(self) -> bytes:
        """The blob of the newest intact checkpoint; raises LookupError if there is none
        (saying how many were damaged)."""
        refs = self._checkpoint_refs()
        if not refs:
            damaged = self.recovery.damaged_checkpoints()
            if damaged:
                raise LookupError(
                    f"{self.path}: no intact checkpoint recovered "
                    f"({len(damaged)} damaged, the newest at step {damaged[-1]})"
                )
            raise LookupError(f"{self.path}: no checkpoint recovered")
        return self._attachment_data(refs[-1][1])


def read_record(path: str | os.PathLike[str]) -> RunRecord:
    """The run record at ``path`` (see ``RunRecord``)."""
    return RunRecord.open(path)


def resume_from_record(path: str | os.PathLike[str]) -> bytes:
    """The newest intact checkpoint blob in the record at ``path``, for
    ``Simulation.from_checkpoint``; raises LookupError if the record holds none."""
    return RunRecord.open(path).last_checkpoint()
