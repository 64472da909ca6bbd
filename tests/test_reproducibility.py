"""The same scene and seed give the same state, bit for bit."""

from __future__ import annotations

import granflow


def final_hash(*overrides: str) -> str:
    sim = granflow.Simulation(granflow.load_scene("small_hopper", ["scene.steps=1500", *overrides]))
    sim.run()
    return sim.finish()["state_sha256"]


def test_same_seed_same_hash() -> None:
    assert final_hash() == final_hash()


def test_other_seed_other_hash() -> None:
    assert final_hash("scene.seed=8") != final_hash("scene.seed=9")


def test_running_in_pieces_matches_one_go() -> None:
    sim = granflow.Simulation(granflow.load_scene("small_hopper", ["scene.steps=1500"]))
    for _ in range(3):
        sim.run(500)
    assert sim.finish()["state_sha256"] == final_hash()


def _drained(seed: int) -> dict:
    """A dozen discs dropped into a sink: the scene empties completely within its steps."""
    scene = granflow.Scene(
        {
            "scene": {"name": "drain", "seed": seed, "dt": 2e-4, "steps": 2500, "gravity": 100.0},
            "particles": {"count": 12, "width": 0.1, "region": [-5.0, 5.0, 0.0, 5.0]},
            "forces": {"hertz": {"Y": 1e6}},
            "sources": {"outlet": {"below": -1.0}},
        }
    )
    sim = granflow.Simulation(scene)
    sim.run()
    return sim.finish()


def test_drained_runs_of_other_seeds_hash_apart() -> None:
    """No particle is left in either, yet their discharge logs differ, and so do the hashes."""
    a, b = _drained(1), _drained(2)
    assert a["particles_remaining"] == b["particles_remaining"] == 0
    assert a["state_sha256"] != b["state_sha256"]
    assert a["state_sha256"] == _drained(1)["state_sha256"]


def test_a_drained_run_does_not_hash_like_an_empty_one() -> None:
    empty = granflow.Simulation(granflow.load_scene("small_hopper", ["particles.count=0"]))
    empty.run(10)
    assert empty.finish()["state_sha256"] != _drained(1)["state_sha256"]


def test_recording_a_run_changes_none_of_its_event_ids(tmp_path) -> None:
    """Checkpoint events are notes about the run: they take no id from its events."""
    from granflow_builtins.record_mcap import McapRecorder

    class Ids(granflow.Observer):
        def __init__(self) -> None:
            self.seen: list[tuple[int | None, str]] = []

        def on_event(self, simulation, event) -> None:  # noqa: ANN001
            self.seen.append((event.id, event.type))

    def ids(recorded: bool) -> list[tuple[int | None, str]]:
        log = Ids()
        extra = [McapRecorder(checkpoint_every=200)] if recorded else []
        scene = granflow.load_scene("small_hopper", ["scene.steps=1500"])
        sim = granflow.Simulation(scene, observers=[log, *extra], output_dir=tmp_path)
        sim.run()
        sim.finish()
        return [(i, kind) for i, kind in log.seen if kind != "checkpoint"]

    recorded = ids(True)
    assert recorded == ids(False)
    assert [i for i, _ in recorded] == list(range(len(recorded)))
