"""The layout of a granflow MCAP record: topics, metadata and attachment names, the point
layout of the particle and wall frames, and the schemas written into the file.

Layout of a granflow MCAP file (zstd chunks; the log time of every message is the simulated
time in nanoseconds, its sequence number the step modulo 2**32):

- ``/granflow/particles``: ``foxglove.PointCloud`` frames, one per ``frames_every`` steps;
  packed little-endian points with fields ``x, y, z`` (float64, z = 0), ``vx, vy``,
  ``diameter`` (float64) and ``id`` (uint32), and ``omega`` (float64, the angular velocity,
  counter-clockwise > 0) after them where the run has rotation. Protobuf by default, with
  the published Foxglove schema (``foxglove-schemas-protobuf``) as the schema's
  FileDescriptorSet, which is what Rerun's MCAP import and Foxglove read; the foxglove JSON
  form (``jsonschema``/``json``, data in base64) on request.
- ``/granflow/walls``: the fixed wall discs, once, as a ``foxglove.PointCloud`` (x, y, z,
  diameter).
- ``/granflow/wall_segments``: the line walls (tag, a, b, friction), JSON, at the start and
  whenever the set changes (a gate that opens).
- ``/granflow/events``: JSON events ``{id, type, step, t, ids, ...}``.
- ``/granflow/stats``: JSON scalar statistics ``{step, t, particles, discharged,
  outflow_rate, kinetic_energy, max_overlap_ratio, contacts}``; ``kinetic_energy`` is
  translational, and a run with rotation adds ``rotational_energy`` (I omega^2 / 2), which
  the schema admits as one of its additional numbers, so that a run without rotation writes
  the same schema and rows as before.
- ``/granflow/measurements/TOPIC``: JSON ``{step, t, ...}``, what observers publish
  (``Simulation.publish``), one channel per topic, opened when first used.
- Metadata ``granflow.run`` (run id, granflow version, units, the scene as JSON, the
  recorder's settings), ``granflow.scene`` (the scene flattened to dotted keys) and, at a
  clean end, ``granflow.summary`` (the run's summary) or ``granflow.end``.
- Attachments ``scene.json`` and ``checkpoint-STEP.npz`` (the blobs of
  ``Simulation.checkpoint()``).
"""

from __future__ import annotations

from typing import Any, TypeAlias

from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from google.protobuf.descriptor import FileDescriptor
from google.protobuf.descriptor_pb2 import FileDescriptorSet

TOPIC_PARTICLES = "/granflow/particles"
TOPIC_WALLS = "/granflow/walls"
TOPIC_WALL_SEGMENTS = "/granflow/wall_segments"
TOPIC_EVENTS = "/granflow/events"
TOPIC_STATS = "/granflow/stats"
TOPIC_MEASUREMENTS = "/granflow/measurements/"  # + the topic an observer publishes on

METADATA_RUN = "granflow.run"
METADATA_SCENE = "granflow.scene"
METADATA_SUMMARY = "granflow.summary"
METADATA_END = "granflow.end"
SCENE_ATTACHMENT = "scene.json"
CHECKPOINT_PREFIX = "checkpoint-"
CHECKPOINT_MEDIA_TYPE = "application/vnd.granflow.checkpoint+npz"
FRAME_ID = "world"
ENCODINGS = ("protobuf", "json")

ElementType: TypeAlias = PackedElementField.NumericType.ValueType  # a packed field's type, an int
PointFields = tuple[tuple[str, int, ElementType], ...]  # (name, byte offset, type)
_F64, _U32 = PackedElementField.FLOAT64, PackedElementField.UINT32
FRAME_FIELDS: PointFields = (
    ("x", 0, _F64),
    ("y", 8, _F64),
    ("z", 16, _F64),
    ("vx", 24, _F64),
    ("vy", 32, _F64),
    ("diameter", 40, _F64),
    ("id", 48, _U32),
)
FRAME_STRIDE = 52
SPIN_FRAME_FIELDS: PointFields = (*FRAME_FIELDS, ("omega", 52, _F64))  # a run with rotation
SPIN_FRAME_STRIDE = 60
WALL_FIELDS: PointFields = (
    ("x", 0, _F64),
    ("y", 8, _F64),
    ("z", 16, _F64),
    ("diameter", 24, _F64),
)
WALL_STRIDE = 32


def time_ns(t: float) -> int:
    """Simulated time (s) as the integer nanoseconds of an MCAP log time."""
    return max(0, int(round(t * 1e9)))


def checkpoint_name(step: int) -> str:
    """The attachment name of the checkpoint taken at ``step``."""
    return f"{CHECKPOINT_PREFIX}{step:012d}.npz"


def checkpoint_step(name: str) -> int | None:
    """The step of a checkpoint's attachment name (``checkpoint_name``); None for any other
    name."""
    digits = name.removeprefix(CHECKPOINT_PREFIX).removesuffix(".npz")
    return int(digits) if name.startswith(CHECKPOINT_PREFIX) and digits.isdigit() else None


def file_descriptor_set(message_class: Any) -> bytes:
    """The serialized FileDescriptorSet of a generated protobuf message class: its file and
    every file it depends on, dependencies first (the schema data of an MCAP channel)."""
    files = FileDescriptorSet()
    seen: set[str] = set()

    def add(file: FileDescriptor) -> None:
        for dependency in file.dependencies:
            if dependency.name not in seen:
                seen.add(dependency.name)
                add(dependency)
        file.CopyToProto(files.file.add())

    add(message_class.DESCRIPTOR.file)
    return files.SerializeToString()


POINT_CLOUD = PointCloud.DESCRIPTOR.full_name  # "foxglove.PointCloud"
POINT_CLOUD_DESCRIPTOR = file_descriptor_set(PointCloud)

POINT_CLOUD_JSON_SCHEMA: dict[str, Any] = {
    "title": POINT_CLOUD,
    "description": "A collection of N-dimensional points (foxglove schema, JSON encoding)",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
        },
        "frame_id": {"type": "string"},
        "pose": {
            "type": "object",
            "properties": {
                "position": {
                    "type": "object",
                    "properties": {a: {"type": "number"} for a in "xyz"},
                },
                "orientation": {
                    "type": "object",
                    "properties": {a: {"type": "number"} for a in "xyzw"},
                },
            },
        },
        "point_stride": {"type": "integer", "minimum": 0},
        "fields": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "name": {"type": "string"},
                    "offset": {"type": "integer", "minimum": 0},
                    "type": {"type": "integer", "minimum": 0, "maximum": 8},
                },
            },
        },
        "data": {"type": "string", "contentEncoding": "base64"},
    },
}

EVENT_SCHEMA: dict[str, Any] = {
    "title": "granflow.Event",
    "description": "A discrete event of a granflow run; extra keys are the event's data",
    "type": "object",
    "properties": {
        "id": {"type": ["integer", "null"]},
        "type": {
            "type": "string",
            "examples": [
                "run_started",
                "inserted",
                "discharged",
                "outlet_opened",
                "clog_started",
                "clog_ended",
                "avalanche",
                "checkpoint",
                "run_stopped",
                "run_ended",
            ],
        },
        "step": {"type": "integer"},
        "t": {"type": "number", "description": "simulated time (s)"},
        "ids": {"type": "array", "items": {"type": "integer"}},
    },
    "required": ["type", "step", "t", "ids"],
    "additionalProperties": True,
}

STATS_SCHEMA: dict[str, Any] = {
    "title": "granflow.Statistics",
    "description": "Scalar statistics of a granflow run at one step (null: not defined)",
    "type": "object",
    "properties": {
        "step": {"type": "integer"},
        "t": {"type": "number"},
        "particles": {"type": ["number", "null"], "description": "particles in play"},
        "discharged": {"type": ["number", "null"], "description": "discharged so far"},
        "outflow_rate": {
            "type": ["number", "null"],
            "description": "particles discharged per unit time since the previous sample",
        },
        "kinetic_energy": {"type": ["number", "null"]},
        "max_overlap_ratio": {
            "type": ["number", "null"],
            "description": "largest overlap now, in mean diameters",
        },
        "contacts": {"type": ["number", "null"], "description": "touching pairs"},
    },
    "required": ["step", "t"],
    "additionalProperties": {"type": ["number", "null"]},
}

MEASUREMENT_SCHEMA: dict[str, Any] = {
    "title": "granflow.Measurement",
    "description": "What an observer published at one step: names -> numbers or arrays",
    "type": "object",
    "properties": {"step": {"type": "integer"}, "t": {"type": "number"}},
    "required": ["step", "t"],
    "additionalProperties": True,
}

SEGMENTS_SCHEMA: dict[str, Any] = {
    "title": "granflow.WallSegments",
    "description": "The line walls present from this step on",
    "type": "object",
    "properties": {
        "step": {"type": "integer"},
        "t": {"type": "number"},
        "segments": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "tag": {"type": "string"},
                    "a": {"type": "array", "items": {"type": "number"}},
                    "b": {"type": "array", "items": {"type": "number"}},
                    "friction": {"type": "number"},
                },
            },
        },
    },
}
