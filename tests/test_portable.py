"""A portable regression: the built-in scenes' numbers after a fixed number of steps, held
against the spread of the same numbers over seeds.

A hopper's flow is chaotic, so another platform (``granflow.bits``) turns the same scene and
seed into another realisation, much as another seed does: the numbers then agree only in
their statistics. Each check allows ``SPREAD`` seed standard deviations around the ensemble
mean, measured here over ``ENSEMBLE`` seeds (``portable.json``); a number that no seed
changed must come out the same. The explicit scenes (``two_discs``, ``slope``) are not
chaotic and are held to rounding. ``python tests/test_portable.py`` measures the ensembles
again (a few minutes on one core).
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

import numpy as np
import pytest
from test_hash_pinned import STEPS  # the same scenes and steps as the pins

import granflow

EXPLICIT = {"two_discs", "slope"}  # no random draw: the seed changes nothing
ENSEMBLE = range(1, 17)
SPREAD = 5.0  # seed standard deviations: a false alarm well below 1e-4 per number
ROUNDING = 1e-9  # relative: what separates platforms on a run that is not chaotic
MEASURED = Path(__file__).with_name("portable.json")


def numbers(name: str, seed: int | None = None) -> dict[str, float]:
    """What the check compares: the summary's counts and largest overlap, and the mean
    height and kinetic energy per particle of the particles left."""
    overrides = [f"scene.steps={STEPS[name]}"] + ([f"scene.seed={seed}"] if seed else [])
    scene = granflow.load_scene(name, overrides)
    scene = scene.with_overrides(observers={})  # observers never change a run: faster without
    sim = granflow.Simulation(scene)
    sim.run()
    summary = sim.finish()
    state = sim.state
    alive = state.alive
    kinetic = 0.5 * state.mass[alive] * np.abs(state.vel[alive]) ** 2
    return {
        "particles_remaining": summary["particles_remaining"],
        "particles_inserted": summary["particles_inserted"],
        "max_overlap_ratio": summary["max_overlap_ratio"],
        "mean_height": float(state.pos[alive].imag.mean()),
        "kinetic_energy_per_particle": float(kinetic.mean()),
    }


def measure() -> dict[str, dict[str, dict[str, float]]]:
    """Each scene's numbers over the ensemble: mean, standard deviation and count."""
    table: dict[str, dict[str, dict[str, float]]] = {}
    for name in sorted(STEPS):
        seeds = [None] if name in EXPLICIT else list(ENSEMBLE)
        runs = [numbers(name, seed) for seed in seeds]
        table[name] = {
            key: {
                "mean": statistics.fmean(r[key] for r in runs),
                "std": statistics.stdev([r[key] for r in runs]) if len(runs) > 1 else 0.0,
                "n": len(runs),
            }
            for key in runs[0]
        }
        print(name, {k: round(v["mean"], 6) for k, v in table[name].items()}, file=sys.stderr)
    return table


@pytest.fixture(scope="module")
def measured() -> dict[str, dict[str, dict[str, float]]]:
    return json.loads(MEASURED.read_text("utf-8"))


@pytest.mark.parametrize("name", sorted(STEPS))
def test_the_scene_falls_within_its_seed_spread(
    name: str, measured: dict[str, dict[str, dict[str, float]]]
) -> None:
    got = numbers(name)
    for key, stats in measured[name].items():
        mean, std = stats["mean"], stats["std"]
        allowed = SPREAD * std if std > 0 else ROUNDING * max(abs(mean), 1e-300)
        assert abs(got[key] - mean) <= allowed, (
            f"{name} {key} = {got[key]!r}: the ensemble of {stats['n']} seeds gives "
            f"{mean:.6g} ± {std:.3g} (allowed ± {allowed:.3g})"
        )


def test_the_ensembles_were_measured_for_every_scene(
    measured: dict[str, dict[str, dict[str, float]]],
) -> None:
    assert set(measured) == set(STEPS)
    for name, stats in measured.items():
        want = 1 if name in EXPLICIT else len(ENSEMBLE)
        assert all(s["n"] == want for s in stats.values()), name


if __name__ == "__main__":
    MEASURED.write_text(json.dumps(measure(), indent=1) + "\n", "utf-8")
    print(f"wrote {MEASURED}", file=sys.stderr)
