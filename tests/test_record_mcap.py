"""The MCAP run record: layout, round trip, truncation, and recovery after a real SIGKILL."""

from __future__ import annotations

import gc
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from granflow_builtins.record_mcap import McapRecorder
from mcap.reader import make_reader

import granflow
from granflow.record.reader import read_record, resume_from_record
from granflow.record.schema import (
    CHECKPOINT_MEDIA_TYPE,
    METADATA_END,
    METADATA_RUN,
    TOPIC_EVENTS,
    TOPIC_PARTICLES,
    TOPIC_STATS,
    TOPIC_WALL_SEGMENTS,
    TOPIC_WALLS,
)

REFILL = ["sources.refill.every=50"]


def _record(tmp_path: Path, steps: int, overrides: list[str] | None = None, **kw):
    scene = granflow.load_scene("small_hopper", overrides or [])
    recorder = McapRecorder(**kw)
    sim = granflow.Simulation(scene, observers=[recorder], output_dir=tmp_path)
    sim.run(steps)
    summary = sim.finish()
    return sim, summary, tmp_path / recorder.file


def test_round_trip(tmp_path: Path) -> None:
    sim, summary, path = _record(
        tmp_path, 5050, REFILL, frames_every=250, stats_every=125, checkpoint_every=2500
    )
    record = read_record(path)
    assert record.complete and record.recovery.lost_bytes == 0
    info = record.info
    assert info.version == granflow.__version__ and info.units == "paper"
    assert info.scene == sim.scene.to_dict() and len(info.run_id) == 32
    s = sim.state
    np.testing.assert_array_equal(info.walls_pos, s.pos_all[: s.n_walls])
    np.testing.assert_array_equal(info.walls_diam, s.diam_all[: s.n_walls])

    frames = list(record.frames())
    assert [f.step for f in frames] == [*range(0, 5001, 250), 5050]  # + the final frame
    last = frames[-1]
    ids, pos, vel, diam = s.live()
    for got, want in ((last.ids, ids), (last.pos, pos), (last.vel, vel), (last.diam, diam)):
        np.testing.assert_array_equal(got, want)  # float64 throughout: exact
    assert last.t == sim.time

    stats = list(record.statistics())
    assert [x.step for x in stats] == [*range(0, 5001, 125), 5050]
    assert set(stats[-1].values) >= {
        "particles",
        "discharged",
        "outflow_rate",
        "kinetic_energy",
        "max_overlap_ratio",
        "contacts",
    }
    assert np.isnan(stats[0].values["outflow_rate"])  # no previous sample
    assert stats[-1].values["particles"] == summary["particles_remaining"]

    events = list(record.events())
    types = [e["type"] for e in events]
    assert types[0] == "run_started" and types[-1] == "checkpoint"  # final one, after run_ended
    assert "discharged" in types and "inserted" in types and "run_ended" in types
    numbered = [e["id"] for e in events if e["id"] is not None]
    assert numbered == list(range(len(numbered)))
    discharged = sum(len(e["ids"]) for e in record.events("discharged"))
    assert discharged == summary["particles_discharged"]
    assert [e["step"] for e in record.events("checkpoint")] == [0, 2500, 5000, 5050]

    steps = [step for step, _ in record.checkpoints()]
    assert steps == record.checkpoint_steps() == [0, 2500, 5000, 5050]
    resumed = granflow.Simulation.from_checkpoint(record.last_checkpoint())
    assert resumed.step == 5050 and resumed.state_sha256() == summary["state_sha256"]
    assert record.summary["state_sha256"] == summary["state_sha256"]


def test_standard_mcap_layout(tmp_path: Path) -> None:
    _, _, path = _record(tmp_path, 300, frames_every=100, stats_every=100, checkpoint_every=0)
    with open(path, "rb") as handle:
        reader = make_reader(handle)
        mcap_summary = reader.get_summary()
        assert mcap_summary is not None and mcap_summary.statistics.chunk_count >= 1
        chunks = {c.compression for c in mcap_summary.chunk_indexes}
        assert chunks == {"zstd"}
        schemas = mcap_summary.schemas
        by_topic = {
            c.topic: (c.message_encoding, schemas[c.schema_id].name, schemas[c.schema_id].encoding)
            for c in mcap_summary.channels.values()
        }
        assert by_topic[TOPIC_PARTICLES] == ("protobuf", "foxglove.PointCloud", "protobuf")
        assert by_topic[TOPIC_WALLS] == ("protobuf", "foxglove.PointCloud", "protobuf")
        for topic in (TOPIC_EVENTS, TOPIC_STATS, TOPIC_WALL_SEGMENTS):
            assert by_topic[topic][0] == "json" and by_topic[topic][2] == "jsonschema"
        counts = {c.topic: 0 for c in mcap_summary.channels.values()}
        for _, channel, message in reader.iter_messages():
            counts[channel.topic] += 1
            if channel.topic == TOPIC_PARTICLES:
                assert message.log_time == round(message.sequence * 2e-4 * 1e9)
        assert counts[TOPIC_PARTICLES] == 4 and counts[TOPIC_WALLS] == 1
        attachments = {a.name: a.media_type for a in reader.iter_attachments()}
        assert attachments["scene.json"] == "application/json"
        assert attachments["checkpoint-000000000300.npz"] == CHECKPOINT_MEDIA_TYPE
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        run = metadata[METADATA_RUN]
        assert run["granflow_version"] == granflow.__version__ and run["units"] == "paper"
        assert metadata["granflow.scene"]["hopper.theta"] == "60.0"


RERUN = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))


@pytest.mark.skipif(RERUN is None, reason="no rerun command")
def test_rerun_imports_frames_as_points(tmp_path: Path) -> None:
    _, _, path = _record(tmp_path, 200, frames_every=100, checkpoint_every=0)
    rrd = tmp_path / "run.rrd"
    subprocess.run(
        [str(RERUN), "mcap", "convert", str(path), "-o", str(rrd)],
        check=True,
        capture_output=True,
        timeout=60,
    )
    printed = subprocess.run(
        [str(RERUN), "rrd", "print", str(rrd)],
        check=True,
        capture_output=True,
        text=True,
        timeout=60,
    ).stdout
    lines = [line for line in printed.splitlines() if TOPIC_PARTICLES in line]
    assert any("Points3D:positions" in line for line in lines)


def test_analysis_from_the_mcap_alone(tmp_path: Path) -> None:
    """What observers publish is recorded, and the analysis of the MCAP equals the analysis
    of the live run."""
    from granflow.analysis.report import analyze
    from granflow.record.memory import MemoryRecord

    scene = granflow.load_scene("small_hopper", ["scene.steps=6000", "observers.density.top=20"])
    live = MemoryRecord(every=100)
    sim = granflow.Simulation(scene, observers=[live, McapRecorder()], output_dir=tmp_path)
    sim.run()
    sim.finish()
    record = read_record(tmp_path / "run.mcap")
    assert record.measurement_topics() == ["density"]
    assert record.measurements("density") == live.measurements("density")
    got, want = analyze(record), analyze(live)
    assert {k: v for k, v in got.results.items() if k != "run_id"} == {
        k: v for k, v in want.results.items() if k != "run_id"
    }
    assert got.arrays.keys() == want.arrays.keys()
    for key, value in want.arrays.items():
        np.testing.assert_array_equal(got.arrays[key], value)


def test_json_frames(tmp_path: Path) -> None:
    sim, _, path = _record(tmp_path, 200, frame_encoding="json", checkpoint_every=0)
    frames = list(read_record(path).frames())
    assert [f.step for f in frames] == [0, 100, 200]
    np.testing.assert_array_equal(frames[-1].pos, sim.state.live()[1])


def test_gate_segments_and_settings(tmp_path: Path) -> None:
    _, _, path = _record(
        tmp_path,
        600,
        ["sources.outlet.opens_at=0.05"],  # a gate that opens at step 250
        frames_every=0,
        stats_every=0,
        checkpoint_every=0,
    )
    record = read_record(path)
    history = list(record.wall_segments())
    assert [step for step, _ in history] == [0, 250]
    assert history[0][1].shape == (1, 2) and history[1][1].shape == (0, 2)
    assert record.info.segments.shape == (1, 2)
    assert list(record.frames()) == [] and record.checkpoint_steps() == [600]


def test_needs_an_output_folder(tmp_path: Path) -> None:
    scene = granflow.load_scene("small_hopper")
    sim = granflow.Simulation(scene, observers=[McapRecorder()])
    with pytest.raises(granflow.SceneError, match="output folder"):
        sim.start()
    explicit = tmp_path / "deep" / "x.mcap"
    sim = granflow.Simulation(scene, observers=[McapRecorder(path=explicit)])
    sim.run(10)
    sim.finish()
    assert read_record(explicit).complete
    with pytest.raises(granflow.SceneError, match="frames_every"):
        McapRecorder(frames_every=-1)


def test_unfinished_run_still_closes_the_file(tmp_path: Path) -> None:
    scene = granflow.load_scene("small_hopper")
    sim = granflow.Simulation(scene, observers=[McapRecorder()], output_dir=tmp_path)
    sim.run(300)
    del sim  # the run ends without finish(), as after an exception
    gc.collect()
    record = read_record(tmp_path / "run.mcap")
    assert record.complete and record.metadata[METADATA_END] == {"finished": "false"}
    assert record.summary is None and [f.step for f in record.frames()] == [0, 100, 200, 300]


def test_truncated_files_yield_their_complete_prefix(tmp_path: Path) -> None:
    _, _, path = _record(
        tmp_path, 1000, frames_every=20, stats_every=20, checkpoint_every=250, chunk_size=8192
    )
    full = path.read_bytes()
    everything = read_record(path)
    all_steps = [f.step for f in everything.frames()]
    cut = tmp_path / "cut.mcap"
    previous = -1
    for size in np.linspace(0, len(full), 97).astype(int):
        cut.write_bytes(full[:size])
        try:
            record = read_record(cut)
        except ValueError as exc:  # before the run's metadata reached the file
            assert size < 8192 and ("not an MCAP" in str(exc) or "no granflow run" in str(exc))
            continue
        steps = [f.step for f in record.frames()]
        assert steps == all_steps[: len(steps)] and len(steps) >= previous
        previous = len(steps)
        assert record.complete == (size == len(full))
        assert record.recovery.valid_bytes <= size
        assert (
            record.checkpoint_steps() == everything.checkpoint_steps()[: len(record.checkpoints())]
        )
        list(record.events())
        list(record.statistics())
    assert previous == len(all_steps)


_KILLED_RUN = """
import sys
import granflow
from granflow_builtins.record_mcap import McapRecorder

scene = granflow.load_scene("small_hopper", {overrides!r})
recorder = McapRecorder(frames_every=20, stats_every=20, checkpoint_every=500, chunk_size=16384)
sim = granflow.Simulation(scene, observers=[recorder], output_dir=sys.argv[1])
sim.run(10**9)
"""


def test_sigkill_loses_at_most_the_open_chunk(tmp_path: Path) -> None:
    script = textwrap.dedent(_KILLED_RUN.format(overrides=REFILL))
    proc = subprocess.Popen([sys.executable, "-c", script, str(tmp_path)])
    path = tmp_path / "run.mcap"
    deadline = time.monotonic() + 60
    try:
        while not (path.exists() and path.stat().st_size > 1_500_000):
            assert proc.poll() is None, "the recording run ended early"
            assert time.monotonic() < deadline, "the recording run is too slow"
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait(30)
    assert proc.returncode == -signal.SIGKILL

    record = read_record(path)
    rec = record.recovery
    assert not record.complete and rec.chunks >= 20
    blob_bound = 64 * 1024  # a checkpoint of this scene is ~35 kB
    assert rec.lost_bytes <= max(16384 + 4096, blob_bound)  # a partial record at most

    frames = list(record.frames())
    last = frames[-1].step
    assert [f.step for f in frames] == list(range(0, last + 1, 20)) and last >= 5000
    stats = [s.step for s in record.statistics()]  # the open chunk may hold the last one
    assert stats == list(range(0, stats[-1] + 1, 20)) and stats[-1] >= last - 20
    checkpoints = record.checkpoint_steps()
    assert checkpoints == list(range(0, checkpoints[-1] + 1, 500)) and len(checkpoints) >= 4
    assert last - 500 <= checkpoints[-1] <= last  # the chunk is closed before a checkpoint
    events = [e for e in record.events() if e["id"] is not None]
    assert [e["id"] for e in events] == list(range(len(events)))
    noted = {e["step"] for e in record.events("checkpoint")}  # the last one's may be lost
    assert noted <= set(checkpoints) and set(checkpoints) - noted <= {checkpoints[-1]}
    assert sum(len(e["ids"]) for e in record.events("discharged")) > 0  # the hopper flows

    # What was recovered is exactly what an uninterrupted run computes ...
    scene = granflow.load_scene("small_hopper", REFILL)
    straight = granflow.Simulation(scene)
    straight.run(last)
    ids, pos, _, _ = straight.state.live()
    np.testing.assert_array_equal(frames[-1].ids, ids)
    np.testing.assert_array_equal(frames[-1].pos, pos)

    # ... and a run resumed from the last recovered checkpoint continues it bit for bit.
    blob = resume_from_record(path)
    out = tmp_path / "resumed"
    parent = record.info.run_id
    resumed = granflow.Simulation.from_checkpoint(
        blob, observers=[McapRecorder(parent_run_id=parent)], output_dir=out
    )
    assert resumed.step == checkpoints[-1]
    end = checkpoints[-1] + 1000
    resumed.run(end - resumed.step)
    got = resumed.finish()
    straight.run(end - straight.step)
    assert got["state_sha256"] == straight.finish()["state_sha256"]
    again = read_record(out / "run.mcap")
    run = again.metadata[METADATA_RUN]
    assert again.complete and run["resumed"] == "true" and run["parent_run_id"] == parent
    assert run["start_step"] == str(checkpoints[-1])
