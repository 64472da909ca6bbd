"""The run's events reach every plugin, and the record, in the order of their ids."""

from __future__ import annotations

from pathlib import Path

import granflow
from granflow.record.reader import read_record


def test_the_record_holds_the_events_in_order(tmp_path: Path) -> None:
    """In a narrow outlet with a short clog ``quiet`` the clogs controller answers a discharge
    with ``clog_ended`` while the discharge is being delivered: the record still holds every
    event after the one before it, ids strictly increasing and steps never falling."""
    scene = granflow.load_scene(
        "small_hopper",
        ["hopper.outlet=5", "controllers.clogs.quiet=0.02", "observers.mcap.frames_every=1000"],
    )
    sim = granflow.Simulation(scene, output_dir=tmp_path)
    sim.run()
    sim.finish()
    events = list(read_record(tmp_path / "run.mcap").events())
    ours = [e for e in events if e["id"] is not None]
    assert sum(e["type"] == "clog_ended" for e in ours) >= 5  # answered discharges
    ids = [e["id"] for e in ours]
    assert ids == list(range(len(ids))), ids
    steps = [e["step"] for e in events]
    assert steps == sorted(steps)
