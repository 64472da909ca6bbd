"""The record speaks the published schemas: the official protobuf decoder reads every frame
as granflow's reader does, and the record format reads nothing of the engine."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp
from granflow_builtins.record_mcap import McapRecorder
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from mcap_protobuf.schema import build_file_descriptor_set

import granflow
from granflow.record.jsonable import jsonable, to_json
from granflow.record.points import encode_point_cloud, pack_points
from granflow.record.reader import read_record
from granflow.record.schema import (
    FRAME_FIELDS,
    FRAME_ID,
    FRAME_STRIDE,
    POINT_CLOUD_DESCRIPTOR,
    TOPIC_PARTICLES,
    TOPIC_WALLS,
    time_ns,
)

RECORD = Path(granflow.__file__).parent / "record"
FORMAT = ("model", "schema", "points", "jsonable", "writer", "recovery", "reader")
_NUMPY = {1: "u1", 2: "i1", 3: "<u2", 4: "<i2", 5: "<u4", 6: "<i4", 7: "<f4", 8: "<f8"}


def _unpack(cloud: PointCloud) -> dict[str, np.ndarray]:
    """The columns of a decoded PointCloud, read from its own fields and stride."""
    n = len(cloud.data) // cloud.point_stride
    return {
        f.name: np.ndarray(
            n, _NUMPY[f.type], cloud.data, offset=f.offset, strides=cloud.point_stride
        )
        for f in cloud.fields
    }


def test_the_official_decoder_reads_every_frame(tmp_path: Path) -> None:
    scene = granflow.load_scene("small_hopper", ["sources.refill.every=50"])
    recorder = McapRecorder(checkpoint_every=0)
    sim = granflow.Simulation(scene, observers=[recorder], output_dir=tmp_path)
    sim.run(5050)
    sim.finish()
    path = tmp_path / "run.mcap"
    ours = list(read_record(path).frames())
    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages(topics=[TOPIC_PARTICLES, TOPIC_WALLS]))
    schemas = {schema.name for schema, _, _, _ in decoded}
    assert schemas == {"foxglove.PointCloud"}
    walls = [cloud for _, channel, _, cloud in decoded if channel.topic == TOPIC_WALLS]
    frames = [(m, cloud) for _, channel, m, cloud in decoded if channel.topic == TOPIC_PARTICLES]
    assert len(walls) == 1 and len(_unpack(walls[0])["x"]) == sim.state.n_walls
    steps = [*range(0, 5001, 100), 5050]
    assert [m.sequence for m, _ in frames] == [f.step for f in ours] == steps
    assert set(ours[-1].ids) != set(ours[0].ids)  # the outlet and the refill change the set
    for (message, cloud), frame in zip(frames, ours, strict=True):
        columns = _unpack(cloud)
        assert cloud.frame_id == "world" and cloud.pose.orientation.w == 1.0
        assert cloud.timestamp.seconds * 10**9 + cloud.timestamp.nanos == message.log_time
        np.testing.assert_array_equal(columns["id"], frame.ids)
        np.testing.assert_array_equal(columns["x"] + 1j * columns["y"], frame.pos)
        np.testing.assert_array_equal(columns["vx"] + 1j * columns["vy"], frame.vel)
        np.testing.assert_array_equal(columns["diameter"], frame.diam)
        assert not columns["z"].any()


def test_the_schema_is_the_published_file_descriptor_set() -> None:
    assert POINT_CLOUD_DESCRIPTOR == build_file_descriptor_set(PointCloud).SerializeToString()


def _imports(module: str) -> list[tuple[int, str, list[str]]]:
    tree = ast.parse((RECORD / f"{module}.py").read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            found.append((node.level, node.module or "", [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            found += [(0, a.name, []) for a in node.names]
    return found


def test_the_record_format_reads_nothing_of_the_engine() -> None:
    """The format modules import each other, granflow's version and outside packages only."""
    for module in FORMAT:
        for level, name, names in _imports(module):
            inside = level == 1 and name in FORMAT
            version = (level, name, names) == (2, "", ["__version__"])
            outside = level == 0 and name.split(".")[0] != "granflow"
            assert inside or version or outside, (
                f"granflow.record.{module} imports {'.' * level}{name} {names}"
            )


def test_jsonable_makes_plain_json() -> None:
    doc = {
        "a": np.float64(1.5),
        "b": (np.int32(2), math.nan),
        "c": np.array([1.0, np.inf]),
        "d": Path("x/y"),
    }
    assert jsonable(doc) == {"a": 1.5, "b": [2, None], "c": [1.0, None], "d": "x/y"}
    assert to_json(doc) == b'{"a":1.5,"b":[2,null],"c":[1.0,null],"d":"x/y"}'
    assert to_json({"n": np.int64(3)}) == b'{"n":3}'


@pytest.mark.parametrize("t", [0.0, 1e-9, 0.25, 12.000000007])
def test_point_cloud_bytes_are_those_of_the_message_built_whole(t: float) -> None:
    """A frame's message is copied from its layout's, made once: the same bytes as building
    every field of it for each frame."""
    rng = np.random.default_rng(3)
    data = pack_points({"x": rng.random(7), "id": np.arange(7)}, FRAME_FIELDS, FRAME_STRIDE)
    sec, nsec = divmod(time_ns(t), 10**9)
    whole = PointCloud(
        timestamp=Timestamp(seconds=sec, nanos=nsec),
        frame_id=FRAME_ID,
        pose=Pose(position=Vector3(), orientation=Quaternion(w=1.0)),
        point_stride=FRAME_STRIDE,
        fields=[PackedElementField(name=n, offset=o, type=k) for n, o, k in FRAME_FIELDS],
        data=data,
    )
    for _ in range(2):  # the layout is not changed by its first use
        assert encode_point_cloud(t, data, FRAME_FIELDS, FRAME_STRIDE) == whole.SerializeToString()
