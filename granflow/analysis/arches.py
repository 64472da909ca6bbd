"""The arch that blocks a hopper's outlet: the chain of fewest touching particles from one
wall to the other at the foot of the pile (the lowest such chain where several tie), found
as a shortest path through the contact graph of the lowest particles. In a narrow rough
wedge the arch may stand well above the outlet, where the walls are several outlets apart:
the search starts from the pile's lowest particle, wherever it is."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..geometry import Hopper

TOUCH = 1e-9  # relative slack in "touching": distance <= (r_i + r_j) (1 + TOUCH)
REACH = 1.5  # the region searched: REACH outlet widths (and two diameters) above the lowest
LOWEST = 1e-3  # per unit of height over the outlet's width: prefers the lowest of equal chains


@dataclass(frozen=True)
class Arch:
    """An arch: ``rows`` index the particles handed to ``find_arch``, from the left wall to
    the right; ``span`` is the horizontal extent of the chain, surface to surface."""

    rows: np.ndarray
    span: float

    @property
    def count(self) -> int:
        return len(self.rows)


def _segment_distance(z: np.ndarray, a: complex, b: complex) -> np.ndarray:
    """Distance from points ``z`` to the segment from ``a`` to ``b``."""
    ab = b - a
    t = np.clip(((z - a) * np.conj(ab)).real / abs(ab) ** 2, 0.0, 1.0)
    return np.asarray(np.abs(z - (a + t * ab)), float)


def wall_touches(
    pos: np.ndarray,
    diam: np.ndarray,
    hopper: Hopper,
    wall_pos: np.ndarray,
    wall_diam: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(touches the left wall, touches the right wall) for each particle: against the wall
    discs where the walls are made of discs, else against the hopper's wall lines."""
    r = 0.5 * diam
    sides = []
    for segment in hopper.segments():
        if len(wall_pos):
            mine = (wall_pos.real < 0) == (segment.tag == "left")
            gap = np.abs(pos[:, None] - wall_pos[mine][None, :])
            reach = (r[:, None] + 0.5 * wall_diam[mine][None, :]) * (1 + TOUCH)
            sides.append((gap <= reach).any(axis=1))
        else:
            sides.append(_segment_distance(pos, segment.a, segment.b) <= r * (1 + TOUCH))
    return sides[0], sides[1]


def lowest(pos: np.ndarray, diam: np.ndarray) -> float:
    """The height of the lowest particle still in the hopper (not falling out below it)."""
    inside = pos.imag > -diam
    return float(pos.imag[inside].min()) if inside.any() else 0.0


def find_arch(
    pos: np.ndarray,
    diam: np.ndarray,
    hopper: Hopper,
    wall_pos: np.ndarray | None = None,
    wall_diam: np.ndarray | None = None,
) -> Arch | None:
    """The arch across ``hopper``'s outlet among particles ``pos`` (complex) of diameters
    ``diam``, the walls being the discs ``wall_pos``/``wall_diam`` (or the hopper's lines when
    there are none); None when no chain of touching particles joins the walls near it."""
    wall_pos = np.empty(0, complex) if wall_pos is None else wall_pos
    wall_diam = np.empty(0) if wall_diam is None else wall_diam
    inside = pos.imag > -diam  # not those already falling out
    if not inside.any():
        return None
    top = lowest(pos, diam) + REACH * hopper.outlet + 2.0 * float(diam.max())
    near = np.flatnonzero(inside & (pos.imag < top))
    z, d = pos[near], diam[near]
    left, right = wall_touches(z, d, hopper, wall_pos, wall_diam)
    if not left.any() or not right.any():
        return None
    n = len(near)
    gap = np.abs(z[:, None] - z[None, :])
    touch = gap <= 0.5 * (d[:, None] + d[None, :]) * (1 + TOUCH)
    np.fill_diagonal(touch, False)
    i, j = np.nonzero(touch)
    # nodes 0..n-1 the particles, n the left wall, n+1 the right wall; entering a particle
    # costs one, plus a little for its height, so the fewest particles win, then the lowest
    cost = 1.0 + LOWEST * np.maximum(z.imag, 0.0) / hopper.outlet
    into_left = np.flatnonzero(left)
    from_right = np.flatnonzero(right)
    rows = np.concatenate((i, np.full(len(into_left), n), from_right))
    cols = np.concatenate((j, into_left, np.full(len(from_right), n + 1)))
    weights = np.concatenate((cost[j], cost[into_left], np.full(len(from_right), 1e-12)))
    graph = coo_matrix((weights, (rows, cols)), shape=(n + 2, n + 2)).tocsr()
    distances, predecessors = dijkstra(graph, indices=[n], return_predecessors=True)
    distance, before = distances[0], predecessors[0]
    if not np.isfinite(distance[n + 1]):
        return None
    chain: list[int] = []
    node = int(before[n + 1])
    while node != n:
        chain.append(node)
        node = int(before[node])
    chain.reverse()
    members = np.asarray(chain, np.intp)
    x, radius = z.real[members], 0.5 * d[members]
    span = float((x + radius).max() - (x - radius).min())
    return Arch(near[members], span)
