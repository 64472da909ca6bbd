"""Contact groups worked in chunks by threads (``numerics.threads``): the same bits as one
thread, whatever the number of chunks; bad settings named."""

from __future__ import annotations

import pytest

import granflow
from granflow.errors import SceneError


def _hash(name: str, *overrides: str) -> str:
    sim = granflow.Simulation(granflow.load_scene(name, list(overrides)))
    sim.run()
    return sim.state_sha256()


@pytest.mark.parametrize("threads", [2, 3, 7])
def test_chunked_steps_give_the_bits_of_one_thread(threads: int) -> None:
    steps = "scene.steps=1500"
    chunked = _hash("small_hopper", steps, f"numerics.threads={threads}", "numerics.thread_from=1")
    assert chunked == _hash("small_hopper", steps)


def test_chunks_carry_line_walls_and_wall_friction_switches() -> None:
    overrides = ("scene.steps=600", "walls.friction=false")
    threaded = (*overrides, "numerics.threads=2", "numerics.thread_from=1")
    assert _hash("fig4", *threaded) == _hash("fig4", *overrides)
    assert _hash("slope", "numerics.threads=2", "numerics.thread_from=1", "scene.steps=800") == (
        _hash("slope", "scene.steps=800")
    )


def test_only_pair_groups_are_chunked() -> None:
    """Line-wall contacts stay whole however low thread_from is: chunks are pair groups."""
    overrides = ['walls.model="line_wall"', "numerics.threads=2", "numerics.thread_from=1"]
    sim = granflow.Simulation(granflow.Scene.load("small_hopper", overrides, ["walls.diameters"]))
    sim.run(1500)
    pool, lines = sim.engine._pool, sim.engine.lines
    assert pool is not None and lines is not None and lines.size
    assert pool.takes(sim.engine.pairs) and not pool.takes(lines)


def test_small_groups_stay_on_one_thread() -> None:
    sim = granflow.Simulation(granflow.load_scene("small_hopper", ["numerics.threads=2"]))
    sim.run(200)
    assert sim.engine.pairs.size and not sim.engine._pool.takes(sim.engine.pairs)


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("numerics.threads=0", "numerics.threads"),
        ("numerics.thread_from=-3", "numerics.thread_from"),
        ('numerics.dtype="float16"', "numerics.dtype"),
    ],
)
def test_bad_numerics_are_named(override: str, field: str) -> None:
    with pytest.raises(SceneError, match=field):
        granflow.load_scene("small_hopper", [override])
