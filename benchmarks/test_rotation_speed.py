"""What rotation costs a step: fig1 (1,500 particles) and fig1_10k (10,000) without and with
``[rotation]`` (spheres' inertia), the engine alone (no observers).

    pytest benchmarks/test_rotation_speed.py --benchmark-only      # ~1.5 min
    pytest benchmarks/test_rotation_speed.py --bench-size tiny     # smoke run, a few s

Both variants of a scene are first advanced to the same step (the hopper packed and
draining: 20,000 steps for fig1, 30,000 for fig1_10k), then take turns at a chunk of steps
each, so that a machine shared with other work slows them alike; the best turn of each is its
speed in particle-steps per second (the variants drain apart, so steps per second would
compare different counts). ``extra_info`` holds both speeds, the particles and contacts left
in each and ``cost_ratio``, the time of a particle-step with rotation over one without. What
they found is in docs/performance.md.
"""

from __future__ import annotations

import math
import time
from typing import Any

import pytest
from test_speed import TINY

import granflow

VARIANTS: dict[str, dict[str, Any]] = {"off": {}, "rotation": {"rotation": {"inertia": "sphere"}}}


def best_rates(sims: dict[str, granflow.Simulation], chunk: int, turns: int) -> dict[str, float]:
    """Best particle-steps per second of each simulation over ``turns`` turns in which each
    runs ``chunk`` steps, one after the other."""
    best = dict.fromkeys(sims, 0.0)
    for _ in range(turns):
        for name, sim in sims.items():
            n = sim.state.n_alive
            start = time.perf_counter()
            sim.run(chunk)
            best[name] = max(best[name], n * chunk / (time.perf_counter() - start))
    return best


@pytest.mark.parametrize(
    ("name", "warm", "chunk", "turns"),
    [("fig1", 20_000, 1_000, 7), ("fig1_10k", 30_000, 500, 7)],
    ids=["fig1", "fig1_10k"],
)
def test_rotation_cost(
    benchmark: Any, tiny: bool, name: str, warm: int, chunk: int, turns: int
) -> None:
    """Both variants warmed to the draining hopper, then timed in alternating turns
    (tiny: 200 steps in, 2 turns of 20 steps)."""
    if tiny:
        warm, chunk, turns = 200, 20, 2
    base = granflow.load_scene(name, TINY[name] if tiny else []).with_overrides(observers={})
    sims = {v: granflow.Simulation(base.with_overrides(**o)) for v, o in VARIANTS.items()}
    for sim in sims.values():
        sim.run(warm)
    rates = benchmark.pedantic(best_rates, args=(sims, chunk, turns), rounds=1, iterations=1)
    benchmark.extra_info.update(
        scene=name,
        warm_steps=warm,
        steps_per_turn=chunk,
        turns=turns,
        particles={v: sim.state.n_alive for v, sim in sims.items()},
        contacts={v: int(sim.engine.pairs.size) for v, sim in sims.items()},
        particle_steps_per_s=rates,
        cost_ratio=rates["off"] / rates["rotation"],
    )
    assert all(math.isfinite(r) and r > 0 for r in rates.values())
    # only the variant with rotation carries spins (which the packed hopper sets turning;
    # the tiny run's particles are still falling)
    assert hasattr(sims["rotation"].state, "omega") and not hasattr(sims["off"].state, "omega")
    assert tiny or abs(sims["rotation"].state.omega).max() > 0
