"""One Record protocol: the MCAP record read back and the record kept in memory offer the
same things, so that the analysis and the converter read either without asking which."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
from granflow_builtins.record_mcap import McapRecorder

import granflow
from granflow.record.memory import MemoryRecord
from granflow.record.reader import RunRecord, read_record

GATE = ["scene.steps=600", "sources.outlet.opens_at=0.05"]  # the gate opens at step 250


def _both(tmp_path: Path) -> tuple[MemoryRecord, RunRecord]:
    memory = MemoryRecord(every=100)
    scene = granflow.load_scene("small_hopper", GATE)
    sim = granflow.Simulation(scene, observers=[memory, McapRecorder()], output_dir=tmp_path)
    sim.run()
    sim.finish()
    return memory, read_record(tmp_path / "run.mcap")


def test_both_records_keep_the_line_walls_history_and_the_topics(tmp_path: Path) -> None:
    memory, recorded = _both(tmp_path)
    kept, read = list(memory.wall_segments()), list(recorded.wall_segments())
    assert [step for step, _ in kept] == [step for step, _ in read] == [0, 250]
    for (_, a), (_, b) in zip(kept, read, strict=True):
        np.testing.assert_array_equal(a, b)
    assert memory.measurement_topics() == recorded.measurement_topics()


def test_a_memory_record_converts_with_its_gate_opening(tmp_path: Path) -> None:
    import rerun as rr

    from granflow.record import rerun_log as rl
    from granflow.record.rerun_convert import convert_record

    memory, _ = _both(tmp_path)
    out = convert_record(memory, tmp_path / "memory.rrd")
    steps = set()
    for chunk in rr.chunk.RrdReader(out).stream():
        if chunk.entity_path == "/" + rl.WALL_LINES and not chunk.is_static:
            steps.update(chunk.to_record_batch().column("step").to_pylist())
    assert steps == {0, 250}  # the gate at the start, none once it has opened


def test_the_record_protocol_is_what_both_offer() -> None:
    from granflow.record.model import Record

    members = {n for n in vars(Record) if not n.startswith("_")} | set(Record.__annotations__)
    assert {"info", "frames", "events", "statistics", "measurements", "wall_segments"} <= members
    for cls in (RunRecord, MemoryRecord):
        for name in members - {"info"}:
            wanted = inspect.signature(getattr(Record, name)).parameters
            offered = inspect.signature(getattr(cls, name)).parameters
            assert list(wanted) == list(offered)[: len(wanted)], (cls, name)
