"""A run resumed from a checkpoint matches the uninterrupted run bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import granflow
from granflow.inputs import read_npz
from granflow.record.memory import MemoryRecord
from granflow.record.reader import read_record


@pytest.mark.parametrize(
    "overrides",
    [
        [],  # the paper's model with Cundall history, particle walls, outlet
        ["sources.refill.every=50"],  # random insertions: the RNG state must be kept
        # extra integrator columns, a gate shut at the checkpoint (gear5 needs dt <= 1.1e-4)
        ['integrator.name="gear5"', "scene.dt=1e-4", "sources.outlet.opens_at=0.42"],
        # spins (in the hash), with insertions and with gear5's spin columns
        ['rotation.inertia="disc"', "sources.refill.every=50"],
        ["rotation={}", 'integrator.name="gear5"', "scene.dt=1e-4"],
    ],
    ids=["paper-model", "refill", "gear5-gate", "rotation-refill", "rotation-gear5"],
)
def test_resume_matches_uninterrupted(overrides: list[str]) -> None:
    scene = granflow.load_scene("small_hopper", overrides)
    straight = granflow.Simulation(scene)
    straight.run(4000)
    blob = straight.checkpoint()
    straight.run(6000)
    expected = straight.finish()

    resumed = granflow.Simulation.from_checkpoint(blob)
    assert resumed.step == 4000
    resumed.run(6000)
    got = resumed.finish()
    assert got["state_sha256"] == expected["state_sha256"]
    for key in ("particles_remaining", "particles_discharged", "particles_inserted", "steps"):
        assert got[key] == expected[key]
    assert expected["particles_discharged"] > 0


def test_garbage_is_not_a_checkpoint() -> None:
    with pytest.raises(ValueError, match="not a granflow checkpoint"):
        granflow.Simulation.from_checkpoint(b"not an npz file")


def test_resuming_from_the_final_checkpoint_counts_one_run_end() -> None:
    sim = granflow.Simulation(granflow.load_scene("small_hopper", ["scene.steps=200"]))
    sim.run()
    sim.finish()
    again = granflow.Simulation.from_checkpoint(sim.checkpoint())
    again.run(100)
    again.finish()
    assert again.event_counts["run_ended"] == 1
    assert again.event_counts["run_started"] == 1


def _refuse(what: str):
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError(f"a resume {what}")

    return refuse


@pytest.mark.parametrize("placement", ["random", "lattice"])
def test_a_resume_places_no_particles(monkeypatch: pytest.MonkeyPatch, placement: str) -> None:
    """A resume takes the particles from the checkpoint and places none first (pile_100k
    would place 100,000 only to overwrite them), yet continues bit for bit."""
    overrides = ["scene.steps=300"]
    if placement == "lattice":
        overrides += ['particles.placement="lattice"', "particles.count=120"]
    scene = granflow.load_scene("small_hopper", overrides)
    straight = granflow.Simulation(scene)
    straight.run()
    blob = straight.checkpoint()
    straight.run(200)
    monkeypatch.setattr(granflow.build, "random_positions", _refuse("placed particles"))
    monkeypatch.setattr(granflow.build, "lattice_positions", _refuse("placed a lattice"))
    resumed = granflow.Simulation.from_checkpoint(blob)
    resumed.run(200)
    assert resumed.state_sha256() == straight.state_sha256()


def test_a_resume_does_not_check_how_the_run_started(monkeypatch: pytest.MonkeyPatch) -> None:
    """Explicit particles are checked for overlaps at step 0 only: a resume, which starts
    elsewhere, neither checks them again nor builds them from the scene."""
    scene = granflow.load_scene("two_discs", ["scene.steps=200"])
    straight = granflow.Simulation(scene)
    straight.run()
    blob = straight.checkpoint()
    monkeypatch.setattr(granflow.overlaps, "check_start", _refuse("checked the start"))
    resumed = granflow.Simulation.from_checkpoint(blob)
    resumed.run(100)
    assert resumed.step == 300


def _after(events: list[dict], step: int) -> list[tuple]:
    """The run's own events after ``step``: type, step, particle ids and data (their ids
    are the run's count, which a resumed run's own start shifts by one)."""
    skip = ("id", "type", "step", "t", "ids")
    return [
        (e["type"], e["step"], tuple(e["ids"]), {k: v for k, v in e.items() if k not in skip})
        for e in events
        if e["id"] is not None and e["step"] > step
    ]


CLOGGING = ["controllers.clogs.quiet=0.02", "scene.steps=7000"]  # clogged from 4500 to 4800


def test_a_run_resumed_inside_a_clog_logs_what_the_straight_run_logs() -> None:
    """The clogs controller's state goes into the checkpoint: resumed at step 4600, inside
    a clog, the run logs that clog's end at step 4800 and every event after the resume step
    as the uninterrupted run does."""
    scene = granflow.load_scene("small_hopper", CLOGGING)
    straight_log, resumed_log = MemoryRecord(every=1000), MemoryRecord(every=1000)
    straight = granflow.Simulation(scene, observers=[straight_log])
    straight.run(4600)
    (clogs,) = straight.controllers
    assert clogs.clogged
    blob = straight.checkpoint()
    straight.run(scene.steps - straight.step)
    expected = straight.finish()
    resumed = granflow.Simulation.from_checkpoint(blob, observers=[resumed_log])
    resumed.run(scene.steps - resumed.step)
    assert resumed.finish()["state_sha256"] == expected["state_sha256"]
    after = _after(list(straight_log.events()), 4600)
    assert ("clog_ended", 4800, (), {}) in after
    assert _after(list(resumed_log.events()), 4600) == after


def test_a_run_resumed_from_its_record_writes_what_the_straight_run_writes(
    tmp_path: Path,
) -> None:
    """Resumed from the checkpoint its record took at step 4600 (inside a clog, in the
    middle of a density window, between two snapshots), the run writes the density means,
    the snapshots and the events after the resume step that the uninterrupted run writes."""
    overrides = [
        *CLOGGING,
        "observers.density.top=20",
        "observers.snapshots.at=[0, 2000, 5000, 7000]",
        "observers.mcap.checkpoint_every=4600",
        "observers.mcap.frames_every=1000",
    ]
    scene = granflow.load_scene("small_hopper", overrides)
    straight = granflow.Simulation(scene, output_dir=tmp_path / "straight")
    straight.run()
    expected = straight.finish()
    blob = dict(read_record(tmp_path / "straight" / "run.mcap").checkpoints())[4600]
    resumed = granflow.Simulation.from_checkpoint(blob, output_dir=tmp_path / "resumed")
    resumed.run(scene.steps - resumed.step)
    assert resumed.finish()["state_sha256"] == expected["state_sha256"]
    for name in ("density.npz", "snapshots.npz"):
        want = read_npz(tmp_path / "straight" / name, name)
        got = read_npz(tmp_path / "resumed" / name, name)
        assert sorted(got) == sorted(want), name
        for key, value in want.items():
            np.testing.assert_array_equal(got[key], value, err_msg=f"{name}: {key}")
    straight_events = list(read_record(tmp_path / "straight" / "run.mcap").events())
    resumed_events = list(read_record(tmp_path / "resumed" / "run.mcap").events())
    assert ("clog_ended", 4800, (), {}) in _after(straight_events, 4600)
    assert _after(resumed_events, 4600) == _after(straight_events, 4600)


def _density_steps(sim: granflow.Simulation) -> list[int]:
    (probe,) = (o for o in sim.observers if type(o).__name__ == "DensityProbe")
    return probe.steps


def test_an_observer_given_other_parameters_on_resuming_starts_anew() -> None:
    """An observer keeps its state across a resume only with the table it had: given
    another window (``--set observers.density.n_avg=50``) the density observer starts at the
    resume step, sampling it, while the unchanged one goes on with the window it was in."""
    scene = granflow.load_scene("small_hopper", ["observers.density.top=20"])
    straight = granflow.Simulation(scene)
    straight.run(4620)
    blob = straight.checkpoint()
    straight.run(200)
    same = granflow.Simulation.from_checkpoint(blob)
    same.run(200)
    assert _density_steps(same) == _density_steps(straight)  # ..., 4699, 4799
    other = scene.with_overrides(**{"observers.density.n_avg": 50})
    changed = granflow.Simulation.from_checkpoint(blob, scene=other)
    changed.run(200)
    assert _density_steps(changed) == [4669, 4719, 4769, 4819]  # from 4620, windows of 50
    assert changed.state_sha256() == straight.state_sha256()


class Checkpointing(granflow.Controller):
    trigger = granflow.At([20])

    def control(self, simulation: granflow.Simulation) -> None:
        simulation.checkpoint()


class CheckpointingPlugin:
    @granflow.hookimpl
    def granflow_controllers(self) -> dict[str, type]:
        return {"checkpointing": Checkpointing}


def test_a_checkpoint_is_taken_between_steps_or_by_an_observer() -> None:
    """Not while sources and controllers act, when some of them have seen the step and
    some not, nor before the run has started (it has no forces to go on from)."""
    manager = granflow.PluginManager()
    manager.register(CheckpointingPlugin())
    scene = granflow.load_scene("small_hopper", ["controllers.checkpointing={}"])
    sim = granflow.Simulation(scene, manager)
    with pytest.raises(granflow.GranflowError, match="not while the sources and controllers"):
        sim.run(50)
    with pytest.raises(granflow.GranflowError, match="once it has started"):
        granflow.Simulation(granflow.load_scene("small_hopper")).checkpoint()
