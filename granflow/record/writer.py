"""Writing a run record: an MCAP file that survives its writer being killed.

Every write goes straight to the operating system (no user-space buffer), and the chunk in
progress is closed before each checkpoint (and the file synced after it), so a run killed at
any moment loses at most the open chunk. The file only ever grows, so what a kill leaves is
a prefix of the file an uninterrupted run would have written (``recovery`` reads it). Each
schema and channel is also written outside the chunks, as it is declared, so that a damaged
chunk never takes the declarations that later chunks' messages need.
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.records import Channel, Schema
from mcap.writer import CompressionType, Writer

from .. import __version__
from .jsonable import to_json
from .model import Frame, Statistics
from .points import encode_point_cloud, pack_points
from .schema import (
    CHECKPOINT_MEDIA_TYPE,
    ENCODINGS,
    EVENT_SCHEMA,
    FRAME_FIELDS,
    FRAME_STRIDE,
    MEASUREMENT_SCHEMA,
    METADATA_END,
    POINT_CLOUD,
    POINT_CLOUD_DESCRIPTOR,
    POINT_CLOUD_JSON_SCHEMA,
    SEGMENTS_SCHEMA,
    SPIN_FRAME_FIELDS,
    SPIN_FRAME_STRIDE,
    STATS_SCHEMA,
    TOPIC_EVENTS,
    TOPIC_MEASUREMENTS,
    TOPIC_PARTICLES,
    TOPIC_STATS,
    TOPIC_WALL_SEGMENTS,
    TOPIC_WALLS,
    WALL_FIELDS,
    WALL_STRIDE,
    checkpoint_name,
    time_ns,
)


class _DirectFile:
    """A binary file without a user-space buffer: each write reaches the operating system at
    once, so a process killed right after a write has lost nothing of it.

    A write the system refuses (a full disk) is undone, so that the file still ends with a
    whole record, and every later write is refused the same way (an OSError naming the
    file): nothing is added after what a full disk cut short.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._raw = open(path, "wb", buffering=0)  # noqa: SIM115 - closed by RecordWriter
        self._pos = 0
        self.refused: tuple[int, str] | None = None  # errno and message of a refused write

    def _error(self) -> OSError:
        assert self.refused is not None
        return OSError(*self.refused, str(self.path))

    def write(self, data: bytes | memoryview) -> int:
        if self.refused is not None:
            raise self._error()
        view = memoryview(data)
        total = len(view)
        try:
            while len(view):
                written = self._raw.write(view)
                view = view[written:]
        except OSError as exc:
            self.refused = (exc.errno or 0, exc.strerror or str(exc))
            with contextlib.suppress(OSError):
                os.ftruncate(self._raw.fileno(), self._pos)
            raise self._error() from None
        self._pos += total
        return total

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        """Nothing is buffered here."""

    def sync(self) -> None:
        """Ask the operating system to put the file on the disk (survives a power cut)."""
        try:
            os.fsync(self._raw.fileno())
        except OSError as exc:
            self.refused = (exc.errno or 0, exc.strerror or str(exc))
            raise self._error() from None

    def close(self) -> None:
        self._raw.close()


class RecordWriter:
    """Writes one run record to ``path`` (``granflow.record.schema`` gives the layout).

    Messages collect in a zstd chunk of about ``chunk_size`` bytes (uncompressed) that is
    written whole when full or on ``flush``; metadata and attachments are written at once.
    ``close`` writes the summary section, leaving a complete, indexed MCAP file.
    """

    def __init__(
        self, path: Path, chunk_size: int = 1 << 20, frame_encoding: str = "protobuf"
    ) -> None:
        if frame_encoding not in ENCODINGS:
            raise ValueError(f"frame_encoding must be one of {ENCODINGS}, got {frame_encoding!r}")
        self.path = Path(path)
        self.frame_encoding = frame_encoding
        self.closed = False
        self._channels: dict[str, int] = {}
        self._measurement_schema: int | None = None
        self._file = _DirectFile(self.path)
        try:
            # mcap's Writer takes any object with write and tell, though it says IO; a RawIOBase
            # it would buffer, which is what _DirectFile is not
            self._mcap = Writer(
                self._file,  # type: ignore[arg-type]
                chunk_size=int(chunk_size),
                compression=CompressionType.ZSTD,
            )
            self._mcap.start(profile="", library=f"granflow {__version__}")
            self._declare_topics()
        except BaseException:  # a disk full from the start: nothing stays open
            self._file.close()
            raise

    def _declare_topics(self) -> None:
        if self.frame_encoding == "protobuf":
            cloud = self._schema(POINT_CLOUD, "protobuf", POINT_CLOUD_DESCRIPTOR)
        else:
            cloud = self._schema(POINT_CLOUD, "jsonschema", to_json(POINT_CLOUD_JSON_SCHEMA))
        for topic in (TOPIC_PARTICLES, TOPIC_WALLS):
            self._channels[topic] = self._channel(topic, self.frame_encoding, cloud)
        for topic, doc in (
            (TOPIC_WALL_SEGMENTS, SEGMENTS_SCHEMA),
            (TOPIC_EVENTS, EVENT_SCHEMA),
            (TOPIC_STATS, STATS_SCHEMA),
        ):
            schema = self._schema(doc["title"], "jsonschema", to_json(doc))
            self._channels[topic] = self._channel(topic, "json", schema)

    def _schema(self, name: str, encoding: str, data: bytes) -> int:
        """Declare a schema (in the chunk that first uses it, and outside the chunks)."""
        schema_id: int = self._mcap.register_schema(name, encoding, data)  # unannotated in mcap
        self._outside_chunks(Schema(id=schema_id, name=name, encoding=encoding, data=data))
        return schema_id

    def _channel(self, topic: str, encoding: str, schema_id: int) -> int:
        """Declare a channel (in the chunk that first uses it, and outside the chunks)."""
        channel_id = self._mcap.register_channel(topic, encoding, schema_id)
        channel = Channel(
            id=channel_id, topic=topic, message_encoding=encoding, schema_id=schema_id, metadata={}
        )
        self._outside_chunks(channel)
        return channel_id

    def _outside_chunks(self, record: Schema | Channel) -> None:
        """Write a record into the data section now; the MCAP writer holds nothing unwritten
        outside its chunk between two calls, so this lands between whole records."""
        builder = RecordBuilder()
        record.write(builder)
        self._file.write(builder.end())

    def _message(self, topic: str, step: int, t: float, data: bytes) -> None:
        ns = time_ns(t)
        self._mcap.add_message(self._channels[topic], ns, data, ns, step % 2**32)

    def write_walls(self, step: int, t: float, pos: np.ndarray, diam: np.ndarray) -> None:
        """The fixed wall discs (complex positions, diameters)."""
        data = pack_points(
            {"x": pos.real, "y": pos.imag, "diameter": diam}, WALL_FIELDS, WALL_STRIDE
        )
        msg = encode_point_cloud(t, data, WALL_FIELDS, WALL_STRIDE, self.frame_encoding)
        self._message(TOPIC_WALLS, step, t, msg)

    def write_segments(
        self, step: int, t: float, segments: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]
    ) -> None:
        """The line walls present now, by tag: (a, b, friction) arrays."""
        listed = []
        for tag, (a, b, f) in segments.items():
            a, b = np.atleast_1d(a), np.atleast_1d(b)
            f = np.broadcast_to(f, a.shape)
            listed += [
                {"tag": tag, "a": [pa.real, pa.imag], "b": [pb.real, pb.imag], "friction": ff}
                for pa, pb, ff in zip(a.tolist(), b.tolist(), f.tolist(), strict=True)
            ]
        self._message(
            TOPIC_WALL_SEGMENTS, step, t, to_json({"step": step, "t": t, "segments": listed})
        )

    def write_frame(self, frame: Frame) -> None:
        """One particle frame as a ``foxglove.PointCloud``."""
        if len(frame.ids) and int(frame.ids.max()) >= 2**32:
            raise ValueError("particle ids beyond 2**32 do not fit the frame's uint32 id field")
        columns = {
            "x": frame.pos.real,
            "y": frame.pos.imag,
            "vx": frame.vel.real,
            "vy": frame.vel.imag,
            "diameter": frame.diam,
            "id": frame.ids,
        }
        fields, stride = FRAME_FIELDS, FRAME_STRIDE
        if frame.omega is not None:
            columns["omega"] = frame.omega
            fields, stride = SPIN_FRAME_FIELDS, SPIN_FRAME_STRIDE
        data = pack_points(columns, fields, stride)
        msg = encode_point_cloud(frame.t, data, fields, stride, self.frame_encoding)
        self._message(TOPIC_PARTICLES, frame.step, frame.t, msg)

    def write_event(self, event: dict[str, Any]) -> None:
        """One event as JSON (needs ``step`` and ``t``)."""
        self._message(TOPIC_EVENTS, int(event["step"]), float(event["t"]), to_json(event))

    def write_statistics(self, stats: Statistics) -> None:
        """One sample of the scalar statistics (non-finite values as null)."""
        doc = {"step": stats.step, "t": stats.t} | {k: float(v) for k, v in stats.values.items()}
        self._message(TOPIC_STATS, stats.step, stats.t, to_json(doc))

    def write_measurement(self, topic: str, step: int, t: float, values: dict[str, Any]) -> None:
        """What an observer published on ``topic`` (names -> numbers or arrays)."""
        channel = TOPIC_MEASUREMENTS + topic
        if channel not in self._channels:
            if self._measurement_schema is None:
                self._measurement_schema = self._schema(
                    MEASUREMENT_SCHEMA["title"], "jsonschema", to_json(MEASUREMENT_SCHEMA)
                )
            self._channels[channel] = self._channel(channel, "json", self._measurement_schema)
        doc = {"step": step, "t": t} | {k: v for k, v in values.items() if k not in ("step", "t")}
        self._message(channel, step, t, to_json(doc))

    def write_metadata(self, name: str, values: dict[str, str]) -> None:
        """A metadata record (written at once, outside the chunks)."""
        self._mcap.add_metadata(name, {str(k): str(v) for k, v in values.items()})

    def write_attachment(self, name: str, media_type: str, t: float, data: bytes) -> None:
        """An attachment (written at once, outside the chunks), logged at simulated ``t``."""
        self._mcap.add_attachment(time.time_ns(), time_ns(t), name, media_type, data)

    def write_checkpoint(self, step: int, t: float, blob: bytes) -> str:
        """Close the open chunk (so that everything up to ``step`` is on disk), then write
        the checkpoint blob as an attachment; returns its name."""
        self.flush()
        name = checkpoint_name(step)
        self.write_attachment(name, CHECKPOINT_MEDIA_TYPE, t, blob)
        return name

    def flush(self, sync: bool = False) -> None:
        """Write the chunk in progress now (if it holds any message); with ``sync``, also
        have the operating system put the file on the disk."""
        if not self.closed:
            self._mcap.flush()
            if sync:
                self._file.sync()

    def close(self, end: dict[str, str] | None = None) -> None:
        """Finish the file: ``end`` (if given) as a ``granflow.end`` metadata record, then
        the last chunk and the summary section; a file whose disk refused a write is left
        as it is, cut short after its last whole record. Safe to call twice."""
        if self.closed:
            return
        self.closed = True
        try:
            if self._file.refused is None:
                if end is not None:
                    self._mcap.add_metadata(METADATA_END, end)
                self._mcap.finish()
        finally:
            self._file.close()
