"""The built-in benchmark scenes (fig1_10k, pile_100k) and the lattice placement behind the
second: they build as their comments say and export to LAMMPS."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import granflow
from granflow.errors import SceneError
from granflow.export import Exportable, export_lammps
from granflow.geometry import place_lattice


def test_fig1_10k_is_fig1_scaled_to_10000() -> None:
    fig1, big = granflow.load_scene("fig1").data, granflow.load_scene("fig1_10k").data
    assert big["particles"]["count"] == 10_000
    assert big["hopper"] == {"theta": 30.0, "outlet": 21.0, "height": 250.0}
    for key in ("forces", "walls", "integrator", "sources"):
        assert big[key] == fig1[key]
    assert big["particles"]["width"] == fig1["particles"]["width"]
    assert "density" not in big["observers"]  # a timed run measures the engine


def test_pile_100k_builds_100000_discs_at_rest_without_overlap() -> None:
    sim = granflow.Simulation(granflow.load_scene("pile_100k"))
    s = sim.state
    assert s.n == 100_000 and not np.any(s.vel)
    pos = np.column_stack((s.pos.real, s.pos.imag))
    pairs = cKDTree(pos).query_pairs(1.0, output_type="ndarray")
    overlap = 1.0 - np.hypot(*(pos[pairs[:, 0]] - pos[pairs[:, 1]]).T)
    assert overlap.max() < 0.016  # only the squeeze: under 1.6 % of d0 at the bottom
    walls = np.column_stack((s.pos_all[: s.n_walls].real, s.pos_all[: s.n_walls].imag))
    dist, k = cKDTree(walls).query(pos)
    assert np.all(dist >= 0.5 * (1.0 + s.diam_all[k]))  # clear of every wall disc
    assert s.pos.imag.min() > 0.5  # above the closed outlet's floor


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("fig1_10k", ["particles.count=300", "hopper.outlet=8", "hopper.height=60"]),
        ("pile_100k", []),
    ],
)
def test_benchmark_scenes_export_to_lammps(name: str, overrides: list[str], tmp_path: Path) -> None:
    sim = Exportable.build(granflow.load_scene(name, overrides))
    info = export_lammps(sim, tmp_path, steps=100)
    header = info.data.read_text()[:400]
    assert f"{sim.state.n + sim.state.n_walls} atoms" in header


def test_lattice_rows_fill_from_the_bottom_and_squeeze_with_depth() -> None:
    sites = place_lattice(np.ones(200), (0.0, 20.0, 0.0, 30.0), gap=0.0, squeeze=0.01)
    y = np.unique(np.round(sites.imag, 9))
    assert np.isclose(y[0], 0.5) and len(sites) == 200
    rise = np.diff(y)
    assert np.all(np.diff(rise) > 0)  # rows nearer the top carry less weight
    assert rise[-1] < np.sqrt(0.75)  # all squeezed: even the top row carries itself


def test_lattice_refuses_what_does_not_fit() -> None:
    with pytest.raises(ValueError, match="sites for"):
        place_lattice(np.ones(50), (0.0, 5.0, 0.0, 5.0))
    scene = granflow.load_scene("pile_100k", ["particles.count=1000000"])
    with pytest.raises(SceneError, match="particles.count"):
        granflow.Simulation(scene)


def test_placement_is_checked_by_name() -> None:
    with pytest.raises(SceneError, match="particles.placement"):
        granflow.load_scene("pile_100k", ['particles.placement="grid"'])
