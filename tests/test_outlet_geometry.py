"""The outlet a hopper scene names is the outlet it builds, for every seed and wall model."""

from __future__ import annotations

import math

import numpy as np
import pytest

import granflow
from granflow.geometry import outlet_gap


def _hopper(theta: float, outlet: float, seed: int, **walls: object) -> granflow.System:
    unset = ["walls.diameters"] if walls.get("model") == "line_wall" else []
    scene = granflow.Scene.load(
        "small_hopper",
        [f"hopper.theta={theta}", f"hopper.outlet={outlet}", f"scene.seed={seed}"]
        + ["particles.count=60"]
        + [f"walls.{k}={v!r}".replace("'", '"') for k, v in walls.items()],
        unset,
    )
    return granflow.System.build(scene, granflow.default_manager())


@pytest.mark.parametrize("theta", [10.0, 30.0, 90.0, 150.0])
def test_particle_wall_gap_is_the_named_outlet_for_every_seed(theta: float) -> None:
    gaps = [_hopper(theta, 8.0, seed).outlet_gap for seed in range(1, 13)]
    np.testing.assert_allclose(gaps, 8.0, rtol=0, atol=1e-12)


def test_gap_is_d_with_smooth_walls_and_line_walls() -> None:
    assert _hopper(30.0, 6.5, 3, diameters=[0.6]).outlet_gap == pytest.approx(6.5, abs=1e-12)
    line = _hopper(30.0, 6.5, 3, model="line_wall")
    assert line.outlet_gap == pytest.approx(6.5, abs=1e-12)


def test_summary_records_the_measured_gap() -> None:
    sim = granflow.Simulation.from_system(_hopper(30.0, 8.0, 2))
    sim.run(1)
    assert sim.finish()["outlet_gap"] == pytest.approx(8.0, abs=1e-12)


def test_rough_wall_rows_leave_no_gap_a_particle_could_pass() -> None:
    """Neighbouring wall discs along a wall (the lowest, moved to the outlet edge, included)
    leave gaps far narrower than the smallest particle (0.8 d0 in small_hopper)."""
    for seed in range(1, 9):
        for theta in (10.0, 30.0, 150.0):
            walls = _hopper(theta, 8.0, seed).walls
            for side in (walls.disc_pos.real < 0, walls.disc_pos.real > 0):
                pos, diam = walls.disc_pos[side], walls.disc_diam[side]
                surface = np.abs(pos[:, None] - pos[None, :]) - 0.5 * (diam[:, None] + diam)
                np.fill_diagonal(surface, np.inf)
                assert surface.min(axis=1).max() < 0.05


def test_outlet_gap_of_discs_is_the_narrowest_surface_distance() -> None:
    left = np.array([-5.0 + 0j, -6.0 + 3j])
    right = np.array([5.0 + 0j, 7.0 + 1j])
    pos = np.concatenate((left, right))
    diam = np.array([2.0, 1.0, 2.0, 1.0])
    assert outlet_gap(pos, diam) == pytest.approx(8.0)
    assert math.isnan(outlet_gap(np.empty(0, complex), np.empty(0)))
