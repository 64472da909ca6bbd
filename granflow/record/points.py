"""Particle and wall frames as ``foxglove.PointCloud`` messages: the points packed with
numpy into the message's ``data`` bytes, the message itself by the published schema's
generated class (or in foxglove's JSON form)."""

from __future__ import annotations

import base64
import functools
import json

import numpy as np
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp

from .schema import FRAME_ID, ElementType, PointFields, time_ns

_F = PackedElementField
NUMPY_TYPES = {
    _F.UINT8: "u1",
    _F.INT8: "i1",
    _F.UINT16: "<u2",
    _F.INT16: "<i2",
    _F.UINT32: "<u4",
    _F.INT32: "<i4",
    _F.FLOAT32: "<f4",
    _F.FLOAT64: "<f8",
}


@functools.lru_cache(maxsize=32)
def points_dtype(fields: PointFields, stride: int) -> np.dtype:
    """The numpy record type of packed points described by foxglove fields (made once for
    each layout: a record writes the same ones again and again)."""
    return np.dtype(
        {
            "names": [f[0] for f in fields],
            "formats": [NUMPY_TYPES[f[2]] for f in fields],
            "offsets": [f[1] for f in fields],
            "itemsize": stride,
        }
    )


def pack_points(columns: dict[str, np.ndarray], fields: PointFields, stride: int) -> bytes:
    """Pack per-point columns (missing ones are zero) into the bytes of a PointCloud."""
    n = len(next(iter(columns.values())))
    packed = np.zeros(n, points_dtype(fields, stride))
    for name, _, _ in fields:
        if name in columns:
            packed[name] = columns[name]
    return packed.tobytes()


def encode_point_cloud(
    t: float, data: bytes, fields: PointFields, stride: int, encoding: str = "protobuf"
) -> bytes:
    """A ``foxglove.PointCloud`` message at simulated time ``t`` in ``encoding``."""
    sec, nsec = divmod(time_ns(t), 10**9)
    if encoding == "json":
        return json.dumps(
            {
                "timestamp": {"sec": sec, "nsec": nsec},
                "frame_id": FRAME_ID,
                "pose": {
                    "position": {"x": 0.0, "y": 0.0, "z": 0.0},
                    "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                },
                "point_stride": stride,
                "fields": [{"name": n, "offset": o, "type": k} for n, o, k in fields],
                "data": base64.b64encode(data).decode(),
            },
            separators=(",", ":"),
        ).encode()
    cloud = PointCloud()
    cloud.CopyFrom(_cloud_layout(fields, stride))
    cloud.timestamp.CopyFrom(Timestamp(seconds=sec, nanos=nsec))
    cloud.data = data
    return cloud.SerializeToString()


@functools.lru_cache(maxsize=32)
def _cloud_layout(fields: PointFields, stride: int) -> PointCloud:
    """What every ``PointCloud`` of a layout has in common (copied, never changed): built
    once, as building it each time costs three times its copy."""
    return PointCloud(
        frame_id=FRAME_ID,
        pose=Pose(position=Vector3(), orientation=Quaternion(w=1.0)),
        point_stride=stride,
        fields=[PackedElementField(name=n, offset=o, type=k) for n, o, k in fields],
    )


def decode_point_cloud(message: bytes, encoding: str) -> np.ndarray:
    """The points of a ``foxglove.PointCloud`` message as a numpy record array."""
    if encoding == "json":
        doc = json.loads(message)
        stride = int(doc["point_stride"])
        fields = tuple(
            (f["name"], int(f["offset"]), ElementType(int(f["type"]))) for f in doc["fields"]
        )
        data = base64.b64decode(doc["data"])
    else:
        cloud = PointCloud.FromString(message)
        stride = cloud.point_stride
        fields = tuple((f.name, f.offset, f.type) for f in cloud.fields)
        data = cloud.data
    known = tuple(f for f in fields if f[2] in NUMPY_TYPES)
    need = max((o + np.dtype(NUMPY_TYPES[k]).itemsize for _, o, k in known), default=0)
    if stride < need or (stride == 0 and data):
        raise ValueError(f"point_stride {stride} does not hold its fields ({need} bytes)")
    dtype = points_dtype(known, stride)
    return np.frombuffer(data, dtype, count=len(data) // stride if stride else 0)
