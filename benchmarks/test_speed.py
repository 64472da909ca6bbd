"""Throughput of the built-in benchmark scenes, threads and memory order (issue 11).

    pytest benchmarks/test_speed.py --benchmark-only          # ~3 min
    pytest benchmarks/test_speed.py --bench-size tiny         # smoke run

Each case builds its scene (observers left out), runs a warm-up, then times rounds of the
same number of steps; ``extra_info`` holds particle-steps per second (best round). The
threads and memory-order cases run their variants side by side in one session, so they see
the same load. What they found is in docs/performance.md.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import granflow

TINY = {
    "fig1": [],
    "fig1_10k": ["particles.count=300", "hopper.outlet=8", "hopper.height=60"],
    "pile_100k": ["particles.count=2000"],
}


def _simulation(name: str, tiny: bool, overrides: tuple[str, ...] = ()) -> granflow.Simulation:
    scene = granflow.load_scene(name, [*(TINY[name] if tiny else []), *overrides])
    scene = scene.with_overrides(observers={})
    return granflow.Simulation(scene)


def _timed(benchmark: Any, sim: granflow.Simulation, warmup: int, steps: int) -> None:
    sim.run(warmup)
    benchmark.pedantic(sim.run, args=(steps,), rounds=3, iterations=1)
    n = sim.state.n_alive
    benchmark.extra_info.update(
        particles=n, contacts=int(sim.engine.pairs.size), steps_per_round=steps
    )
    if benchmark.stats is not None:  # None under --benchmark-disable
        benchmark.extra_info["particle_steps_per_s"] = n * steps / benchmark.stats.stats.min


@pytest.mark.parametrize(
    ("name", "warmup", "steps"),
    [("fig1_10k", 30_000, 2_000), ("pile_100k", 100, 200)],
    ids=["fig1_10k", "pile_100k"],
)
def test_benchmark_scene(benchmark: Any, tiny: bool, name: str, warmup: int, steps: int) -> None:
    """fig1_10k once its poured particles have landed (30,000 steps), pile_100k at once."""
    sim = _simulation(name, tiny)
    _timed(benchmark, sim, 200 if tiny else warmup, 50 if tiny else steps)


@pytest.mark.parametrize("threads", [1, 2])
def test_threads(benchmark: Any, tiny: bool, threads: int) -> None:
    """pile_100k worked by one or two threads (the same bits either way)."""
    extra = ("numerics.thread_from=1",) if tiny else ()
    sim = _simulation("pile_100k", tiny, (f"numerics.threads={threads}", *extra))
    _timed(benchmark, sim, 20 if tiny else 100, 20 if tiny else 200)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize(
    ("name", "warmup", "steps"),
    [("fig1", 30_000, 5_000), ("fig1_10k", 30_000, 2_000), ("pile_100k", 100, 200)],
)
def test_precision(
    benchmark: Any, tiny: bool, name: str, warmup: int, steps: int, dtype: str
) -> None:
    """Each benchmark scene with its contacts in double and in single precision
    (``numerics.dtype``); what single precision costs in accuracy is in docs/pareto.md."""
    sim = _simulation(name, tiny, (f'numerics.dtype="{dtype}"',))
    _timed(benchmark, sim, 200 if tiny else warmup, 50 if tiny else steps)


@pytest.mark.parametrize("sort_from", [1, 10**9], ids=["sorted", "unsorted"])
def test_memory_order(benchmark: Any, tiny: bool, sort_from: int) -> None:
    """pile_100k with its particles shuffled in memory at the start (ids with them), with
    and without the Z-order sort at each rebuild."""
    sim = _simulation("pile_100k", tiny, (f"neighbours.sort_from={sort_from}",))
    sim.state.reorder(np.random.default_rng(0).permutation(sim.state.n))
    _timed(benchmark, sim, 20 if tiny else 100, 20 if tiny else 200)


def test_step_census(benchmark: Any, tiny: bool) -> None:
    """The counts of benchmarks/step_census.py on pile_100k (tiny: small_hopper)."""
    import step_census

    name, warmup, steps = ("small_hopper", 200, 10) if tiny else ("pile_100k", 100, 20)
    row = benchmark.pedantic(step_census.census, args=(name, steps, warmup), rounds=1)
    benchmark.extra_info.update({k: v for k, v in row.items() if k != "calls"})
    # most calls write into work arrays (41 of 55 made a new array before); a rebuild in the
    # window adds its few dozen
    assert row["calls per step"] > 20 and row["new arrays per step"] < row["calls per step"] / 5
