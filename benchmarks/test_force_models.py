"""Per-step cost of each force-model combination on a settled pile and a flowing hopper.

The ladder (``hoppers.FORCE_MODELS``): hooke; hertz; hertz + normal_dashpot; + viscous_shear;
+ cundall (the paper's model), each with velocity Verlet, at N = 1,500 / 10,000 / 100,000
(``--bench-size tiny``: 200 particles, 5 steps). The hoppers are the paper's Fig. 1 scaled to
N (``benchmarks/hoppers.py``); the settled pile and the flowing hopper are built once per N
and cached as checkpoints under ``.benchmarks/piles/``.

Run: ``pytest benchmarks/test_force_models.py --benchmark-only`` (add
``--benchmark-json=out.json`` to keep the extra_info: particle_steps_per_s and more).
Nothing here asserts a time.
"""

from __future__ import annotations

from typing import Any

import hoppers
import pytest


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "n" in metafunc.fixturenames:
        metafunc.parametrize("n", hoppers.sizes(metafunc.config), ids=lambda n: f"N{n}")


@pytest.mark.parametrize("state", ["settled", "flowing"])
@pytest.mark.parametrize("model", list(hoppers.FORCE_MODELS))
def test_force_model_step_cost(benchmark: Any, model: str, state: str, n: int) -> None:
    """Particle-steps per second of one force model (velocity Verlet, dt = 2e-4)."""
    pile = hoppers.flowing_hopper(n) if state == "flowing" else hoppers.settled_pile(n)
    sim = hoppers.from_pile(pile, forces=hoppers.FORCE_MODELS[model])
    benchmark.group = f"force-models-{state}-N{n}"
    info = hoppers.bench_run(benchmark, sim, n)
    benchmark.extra_info.update(pile.info(), model=model, integrator="velocity_verlet", dt=2e-4)
    assert info["measured_particle_steps"] > 0
    assert [type(law).__name__ for law in sim.engine.force_laws]  # the model was built
