"""The system a run acts on, built from a scene or restored from a checkpoint, and the
parts a simulation is put together from."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import granflow
from granflow import checkpoint
from granflow.export import Exportable, write_lammps


def test_a_built_system_runs_as_the_scene_does() -> None:
    """``Simulation.from_system`` of ``System.build(scene)`` is ``Simulation(scene)``."""
    scene = granflow.load_scene("small_hopper", ["scene.steps=600"])
    plain = granflow.Simulation(scene)
    plain.run()
    system = granflow.System.build(scene, granflow.default_manager())
    assert system.state.n == scene.table("particles")["count"] and system.outlet_gap > 0
    by_hand = granflow.Simulation.from_system(system)
    assert by_hand.state is system.state and by_hand.scene is scene
    by_hand.run()
    assert by_hand.state_sha256() == plain.state_sha256()


def test_a_restored_system_is_the_saved_one_with_its_generator() -> None:
    """``System.restore`` gives the particles as saved and the generator where it was: its
    next draws are the ones the checkpointed run would have made."""
    scene = granflow.load_scene("small_hopper", ["scene.steps=300", "sources.refill.every=50"])
    sim = granflow.Simulation(scene)
    sim.run(5000)
    assert sim.event_counts["inserted"] > 0  # the refill has drawn diameters and places
    meta, arrays = checkpoint.read(sim.checkpoint())
    system = checkpoint.restore_system(scene, granflow.default_manager(), meta, arrays)
    s, saved = system.state, sim.state
    assert (s.n, s.n_walls, s.next_id) == (saved.n, saved.n_walls, saved.next_id)
    for name in ("pos_all", "vel_all", "diam_all", "ids", "alive", "mass", "acc"):
        np.testing.assert_array_equal(getattr(s, name), getattr(saved, name))
    np.testing.assert_array_equal(system.walls.disc_pos, sim.system.walls.disc_pos)
    assert system.mean_diameter == sim.system.mean_diameter
    assert system.outlet_gap == sim.system.outlet_gap
    np.testing.assert_array_equal(system.draw_diameters(5), sim.system.draw_diameters(5))


def test_a_checkpoint_of_another_wall_count_is_refused() -> None:
    """A checkpoint restored for a scene whose walls differ is refused, naming both counts."""
    scene = granflow.load_scene("small_hopper", ["scene.steps=10"])
    sim = granflow.Simulation(scene)
    sim.run()
    meta, arrays = checkpoint.read(sim.checkpoint())
    taller = scene.with_overrides(**{"hopper.height": 60.0})
    with pytest.raises(ValueError, match=r"checkpoint has \d+ wall discs, this scene builds"):
        checkpoint.restore_system(taller, granflow.default_manager(), meta, arrays)


def test_an_export_assembles_no_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The exporter needs the particle state, the walls and the built plugins, not a run:
    ``Exportable.build`` makes no engine (no contact lists, no neighbour search)."""

    def no_engine(*args: object, **kwargs: object) -> None:
        raise AssertionError("an export made an engine")

    monkeypatch.setattr(granflow.engine.Engine, "__init__", no_engine)
    script = write_lammps(Exportable.build(granflow.load_scene("small_hopper")), tmp_path)
    assert "read_data small_hopper.data" in script.read_text()
