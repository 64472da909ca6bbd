"""A run resumed from a checkpoint matches the uninterrupted run bit for bit."""

from __future__ import annotations

import pytest

import granflow


@pytest.mark.parametrize(
    "overrides",
    [
        [],  # the paper's model with Cundall history, particle walls, outlet
        ["sources.refill.every=50"],  # random insertions: the RNG state must be kept
        # extra integrator columns, a gate shut at the checkpoint (gear5 needs dt <= 1.1e-4)
        ['integrator.name="gear5"', "scene.dt=1e-4", "sources.outlet.opens_at=0.42"],
    ],
    ids=["paper-model", "refill", "gear5-gate"],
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
