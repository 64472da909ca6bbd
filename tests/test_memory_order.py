"""Memory order (``neighbours.sort_from``): from that many particles each rebuild puts the
particles in Z order and builds the lists in memory order. Ids, events, checkpoints and the
physics stay as they were; only the order of sums (and so the last bits) moves."""

from __future__ import annotations

import numpy as np

import granflow
from granflow.cellgrid import z_order

SORTED = ["neighbours.sort_from=1"]


def _by_id(sim: granflow.Simulation) -> tuple[np.ndarray, np.ndarray]:
    ids, pos, _, _ = sim.state.live()
    order = np.argsort(ids)
    return ids[order], pos[order]


def test_each_rebuild_puts_the_particles_in_z_order() -> None:
    sim = granflow.Simulation(granflow.load_scene("small_hopper", SORTED))
    sim.run(3000)
    assert sim.engine.neighbours.rebuilds > 3
    s = sim.state
    ref = sim.engine.neighbours.reference  # the positions at the last rebuild, in memory order
    assert np.array_equal(z_order(ref, float(s.diam.max())), np.arange(s.n))
    assert not np.array_equal(s.ids, np.sort(s.ids))  # the memory order is not the ids'
    i = sim.engine.pairs.i
    assert np.all(np.diff(i) >= 0)  # the list follows memory order


def test_sorted_runs_follow_the_same_physics_and_events() -> None:
    overrides = ["scene.steps=3000"]
    plain = granflow.Simulation(granflow.load_scene("small_hopper", overrides))
    plain.run()
    ordered = granflow.Simulation(granflow.load_scene("small_hopper", overrides + SORTED))
    ordered.run()
    ids_a, pos_a = _by_id(plain)
    ids_b, pos_b = _by_id(ordered)
    assert np.array_equal(ids_a, ids_b)
    assert np.allclose(pos_a, pos_b, rtol=0, atol=1e-6)  # rounding only, this early
    assert plain.event_counts == ordered.event_counts


def test_sorted_runs_are_deterministic_and_resume_bit_for_bit() -> None:
    scene = granflow.load_scene("small_hopper", SORTED)
    straight = granflow.Simulation(scene)
    straight.run(3000)
    blob = straight.checkpoint()
    straight.run(4000)
    expected = straight.finish()
    resumed = granflow.Simulation.from_checkpoint(blob)
    resumed.run(4000)
    assert resumed.finish()["state_sha256"] == expected["state_sha256"]
    again = granflow.Simulation(scene)
    again.run(7000)
    assert again.finish()["state_sha256"] == expected["state_sha256"]
    assert expected["particles_discharged"] > 0


def test_a_sorted_state_hashes_like_the_same_state_in_any_order() -> None:
    sim = granflow.Simulation(granflow.load_scene("small_hopper"))
    before = sim.state.sha256()
    sim.state.reorder(np.random.default_rng(0).permutation(sim.state.n))
    assert sim.state.sha256() == before


def test_a_list_in_memory_order_is_sorted_by_i_then_j() -> None:
    """The memory-ordered list is its distinct pairs in (i, j) order: the one order
    ``np.lexsort((j, i))`` gives, however the list sorts them."""
    sim = granflow.Simulation(granflow.load_scene("small_hopper", SORTED))
    sim.run(2000)
    pairs = sim.engine.pairs
    i, j = pairs.i, pairs.j
    assert len(i) > 50 and len(np.unique(i * len(sim.state.diam_all) + j)) == len(i)
    assert np.array_equal(np.lexsort((j, i)), np.arange(len(i)))
    shuffled = np.random.default_rng(0).permutation(len(i))
    pairs.set_list(sim.state, i[shuffled], j[shuffled], "index")
    assert np.array_equal(pairs.i, i) and np.array_equal(pairs.j, j)
