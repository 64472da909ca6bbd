"""Wall time of the paper's full Fig. 1 run (140,000 steps), the issue's speed target.

The engine alone: the scene's density observer (which samples every step for the paper's
100-step means) is left out, as in the LAMMPS comparison (``test_user_run.py`` measures
what it and the recorders add).
Run: ``pytest benchmarks/test_fig1.py --benchmark-only``; ``--bench-size tiny`` runs
2,000 steps instead.
"""

from __future__ import annotations

import granflow


def run_fig1(steps: int) -> dict:
    scene = granflow.Scene.load("fig1", [f"scene.steps={steps}"], ["observers.density"])
    sim = granflow.Simulation(scene)
    sim.run()
    return sim.finish()


def test_fig1_full_run(benchmark, tiny: bool) -> None:
    steps = 2_000 if tiny else 140_000
    summary = benchmark.pedantic(run_fig1, args=(steps,), rounds=1, iterations=1)
    benchmark.extra_info.update(
        steps=summary["steps"],
        particle_steps_per_s=summary["particle_steps_per_s"],
        particles_remaining=summary["particles_remaining"],
        particles_discharged=summary["particles_discharged"],
        neighbour_rebuilds=summary["neighbour_rebuilds"],
    )
    assert summary["steps"] == steps
