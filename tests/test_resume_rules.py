"""What a resumed run may change is read from the declarations: a key whose Param says it
leaves the physics alone (scene.steps, the threads, a name), any observer's parameter (an
observer only reads), and a plugin parameter declared so; nothing else."""

from __future__ import annotations

import pytest

import granflow
from granflow.params import Param, declare, positive_real
from granflow.resume import physics_changes


class Tally(granflow.Source):
    """Counts nothing; ``every`` is how often it wakes, ``label`` only names it."""

    @declare(
        every=Param(positive_real, "how often it wakes"),
        label=Param(positive_real, "a tag of the run's own, for reports", physics=False),
    )
    def __init__(self, every: float = 1.0, label: float = 1.0) -> None:
        self.every, self.label = every, label

    def apply(self, simulation: granflow.Simulation) -> None:
        """Nothing to do."""


class TallyPlugin:
    @granflow.hookimpl
    def granflow_sources(self) -> dict:
        return {"tally": Tally}


@pytest.fixture
def plugins() -> granflow.PluginManager:
    manager = granflow.PluginManager()
    manager.register(TallyPlugin())
    return manager


SCENE = granflow.load_scene("small_hopper", ["sources.tally.every=2", "sources.tally.label=1"])


@pytest.mark.parametrize(
    ("change", "physics"),
    [
        ({"scene.steps": 99}, False),
        ({"scene.name": "renamed"}, False),
        ({"numerics.threads": 2}, False),
        ({"observers.snapshots": {"at": [5]}}, False),
        ({"sources.tally.label": 7.0}, False),
        ({"sources.tally.every": 3.0}, True),
        ({"forces.cundall.mu": 0.1}, True),
        ({"scene.dt": 1e-4}, True),
        ({"walls.diameters": [0.5]}, True),
        ({"numerics.dtype": "float32"}, True),
        ({"controllers.clogs": {"quiet": 0.5}}, True),
    ],
)
def test_the_declarations_say_what_a_resume_may_change(
    plugins: granflow.PluginManager, change: dict, physics: bool
) -> None:
    changed = SCENE.with_overrides(**change)
    found = physics_changes(SCENE, changed, plugins)
    assert bool(found) is physics, found
    if physics:
        assert found[0].startswith(next(iter(change)))
