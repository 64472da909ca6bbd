"""Random placement: every particle placed without overlap, or a refusal that is true."""

from __future__ import annotations

import numpy as np
import pytest

import granflow
from granflow.geometry import place_random


def test_a_placement_finished_in_its_last_round_is_kept() -> None:
    pos, diam = place_random(np.random.default_rng(1), np.ones(1), (0, 10, 0, 10), max_rounds=1)
    assert len(pos) == 1 and diam.tolist() == [1.0]


@pytest.mark.parametrize("seed", [2, 3])
def test_a_dense_fill_places_its_last_particles(seed: int) -> None:
    """fig1_10k fills its hopper to 94 % of what random placement manages: seeds 2 and 3
    need more than 200 rounds for their last particles."""
    scene = granflow.load_scene("fig1_10k", [f"scene.seed={seed}"])
    sim = granflow.Simulation(scene)
    assert sim.state.n == 10_000
    gaps = np.abs(sim.state.pos[:, None] - sim.state.pos[None, :200])  # a sample, not all
    touching = 0.5 * (sim.state.diam[:, None] + sim.state.diam[None, :200])
    np.fill_diagonal(gaps[:200], np.inf)
    assert (gaps >= touching).all()
