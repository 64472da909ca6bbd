"""The run driver: one way from a scene or a record to summary.json, for ``granflow run``,
``run --resume`` and a study's worker; what recorders need from outside the scene reaches
them through their declared type."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from granflow_builtins.record_rerun import RerunRecorder

import granflow
from granflow import driver
from granflow.cli import main
from granflow.record.reader import read_record
from granflow.record.recorder import LiveRecorder, Recorder
from granflow.record.schema import METADATA_RUN

TINY = ["scene.steps=40", "particles.count=10"]


def test_a_run_writes_its_summary_with_the_counts_and_what_extra_adds(tmp_path: Path) -> None:
    scene = granflow.load_scene("small_hopper", TINY)
    with driver.prepared(lambda: driver.fresh(scene, tmp_path / "r")) as run:
        assert run.warnings == [] and run.steps == 40
        summary = run.go(count_at=[30, 10], extra=lambda: {"note": "kept"})
    written = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert written == summary and summary["steps"] == 40 and summary["note"] == "kept"
    assert list(summary)[-3:] == [
        "particles_remaining_at_10",
        "particles_remaining_at_30",
        "note",
    ]
    assert not (tmp_path / "r" / ".granflow.lock").exists()  # released with the block
    alone = granflow.Simulation(scene)
    alone.run()
    assert summary["state_sha256"] == alone.finish()["state_sha256"]  # the same run


def test_warnings_of_building_and_the_preflight_come_once_each(tmp_path: Path) -> None:
    scene = granflow.load_scene("small_hopper", [*TINY, "sources.outlet.opens_at=0.00131"])
    with driver.prepared(lambda: driver.fresh(scene, tmp_path)) as run:
        (message,) = run.warnings
        assert "sources.outlet.opens_at" in message and "step 7" in message


def test_a_refused_run_leaves_nothing(tmp_path: Path) -> None:
    scene = granflow.load_scene("small_hopper", [*TINY, "scene.dt=0.01"])
    with pytest.raises(granflow.InstabilityError):
        with driver.prepared(lambda: driver.fresh(scene, tmp_path / "r")):
            raise AssertionError("a run past the stable dt never gets here")
    assert not (tmp_path / "r").exists()


class Impostor(granflow.Observer):
    """An observer with the attributes the recorders have, but not their type."""

    def __init__(self) -> None:
        self.stream_to: str | None = None
        self.parent_run_id: str | None = None


def test_live_recorders_are_found_by_their_type_not_their_attributes(tmp_path: Path) -> None:
    impostor, rerun = Impostor(), RerunRecorder()
    scene = granflow.load_scene("small_hopper", TINY)

    def launch() -> driver.Launch:
        sim = granflow.Simulation(scene, observers=[impostor, rerun], output_dir=tmp_path)
        return driver.Launch(sim, tmp_path, 40)

    with driver.prepared(launch) as run:
        assert run.recorders(LiveRecorder) == [rerun]
        assert run.recorders(Recorder) == [rerun]
    assert isinstance(rerun, LiveRecorder) and not isinstance(impostor, Recorder)
    rerun.stream("rerun+http://127.0.0.1:1/proxy")
    assert rerun.stream_to == "rerun+http://127.0.0.1:1/proxy" and impostor.stream_to is None


def test_a_resumed_run_tells_its_recorders_which_run_it_continues(tmp_path: Path) -> None:
    first, second = tmp_path / "a", tmp_path / "b"
    tiny = ["small_hopper", "--steps", "200", "--set", "particles.count=10", "--quiet"]
    assert main(["run", *tiny, "--out", str(first)]) == 0
    resume = ["run", "--resume", str(first / "run.mcap"), "--steps", "100", "--quiet"]
    assert main([*resume, "--out", str(second)]) == 0
    parent = read_record(first / "run.mcap").metadata[METADATA_RUN]
    child = read_record(second / "run.mcap").metadata[METADATA_RUN]
    assert child["parent_run_id"] == parent["run_id"] != child["run_id"]
    assert child["resumed"] == "true" and parent["parent_run_id"] == ""


def test_a_study_run_clears_what_a_killed_attempt_left(tmp_path: Path) -> None:
    from granflow.study.runner import execute, run_dir

    scene = granflow.load_scene("small_hopper", TINY).data
    task: dict[str, Any] = {
        "key": "k",
        "scene": scene,
        "steps": 40,
        "remaining_at": [20],
        "analyze": False,
    }
    folder = run_dir(tmp_path, "k")
    folder.mkdir(parents=True)
    (folder / "run.rrd").write_bytes(b"cut short")  # a worker killed mid-run left this
    files = execute(task, str(tmp_path))
    assert not (folder / "run.rrd").exists()  # this run records nothing: nothing stale stays
    summary = files["summary"]
    assert summary["steps"] == 40 and "particles_remaining_at_20" in summary
    assert summary["task_time_s"] >= summary["wall_time_s"] > 0
