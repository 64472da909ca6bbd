"""The pair search of a rebuild: SciPy's cKDTree (what ``PairContacts.rebuild`` uses) against
a cell list written in numpy, on random discs at the density of a pile.

    pytest benchmarks/test_neighbour_search.py --benchmark-only

The cell list bins the points into square cells of side r, sorts them by cell, pairs each
cell with itself and four of its neighbours through ``granflow.cellgrid.expand``, and keeps
the pairs closer than r: about 7.6 candidates per point for 3 real pairs, each a few numpy
passes. Both give the same set of pairs (asserted); which is faster is what this measures
(docs/performance.md: the tree, by 1.25-1.3x from 10,000 points on).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.spatial import cKDTree

from granflow.cellgrid import expand

REACH = 1.3  # d0: the largest diameter of w = 0.1 plus the default skin of 0.2 d0


def tree_pairs(pos: np.ndarray, r: float) -> np.ndarray:
    """Pairs (i < j) closer than r, by cKDTree as a rebuild does it."""
    tree = cKDTree(np.column_stack((pos.real, pos.imag)), balanced_tree=False, compact_nodes=False)
    return tree.query_pairs(r, output_type="ndarray")


def cell_pairs(pos: np.ndarray, r: float) -> np.ndarray:
    """Pairs (i, j) closer than r, by a cell list in numpy (each pair once)."""
    cx = ((pos.real - pos.real.min()) / r).astype(np.int64) + 1
    cy = ((pos.imag - pos.imag.min()) / r).astype(np.int64) + 1
    nx = int(cx.max()) + 2
    cell = cy * nx + cx  # a ring of empty cells around the points: no bounds checks
    order = np.argsort(cell, kind="stable")
    sorted_cell = cell[order]
    counts = np.bincount(sorted_cell, minlength=(int(cy.max()) + 2) * nx)
    starts = np.cumsum(counts) - counts
    first, second = [], []
    for offset in (0, 1, nx - 1, nx, nx + 1):  # itself, then E, NW, N, NE
        other = sorted_cell + offset
        a, b = expand(starts[other], counts[other])
        if offset == 0:
            a, b = a[b > a], b[b > a]
        first.append(a)
        second.append(b)
    a, b = np.concatenate(first), np.concatenate(second)
    sorted_pos = pos[order]
    d = sorted_pos[b] - sorted_pos[a]
    near = d.real * d.real + d.imag * d.imag < r * r
    return np.column_stack((order[a[near]], order[b[near]]))


def pile(n: int) -> np.ndarray:
    """n random points at 0.9 per d0^2 (complex)."""
    rng = np.random.default_rng(0)
    side = np.sqrt(n / 0.9)
    return rng.uniform(0, side, n) + 1j * rng.uniform(0, side, n)


@pytest.mark.parametrize("search", ["cKDTree", "numpy cells"])
@pytest.mark.parametrize("n", [1_500, 10_000, 100_000])
def test_pair_search(benchmark: Any, tiny: bool, n: int, search: str) -> None:
    pos = pile(200 if tiny else n)
    find = tree_pairs if search == "cKDTree" else cell_pairs
    pairs = benchmark(find, pos, REACH)
    expected = {tuple(p) for p in np.sort(tree_pairs(pos, REACH), axis=1).tolist()}
    assert {tuple(p) for p in np.sort(pairs, axis=1).tolist()} == expected
    benchmark.extra_info.update(points=len(pos), pairs=len(pairs))
