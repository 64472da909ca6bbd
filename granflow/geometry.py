"""Hopper geometry and the placement of particles: random non-overlapping, or on a lattice."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .interfaces import Segment


@dataclass(frozen=True)
class Hopper:
    """A wedge hopper: full opening angle ``theta`` (degrees) between its walls, a gap
    ``outlet`` between their lower ends at y = 0, walls rising to y = ``height``. Placement,
    the outlet gate and the refill all ask this one object about the wedge.

    A 90-degree hopper with an outlet of 4 widens by 2 at every unit of height:

    >>> hopper = Hopper(theta=90.0, outlet=4.0, height=10.0)
    >>> round(hopper.half_width(3.0), 9)
    5.0
    >>> inside = hopper.interior(margin=0.5)
    >>> inside(np.array([0.0 + 1.0j, 2.9 + 1.0j, 0.0 - 0.1j])).tolist()
    [True, False, False]
    >>> round(hopper.area(0.0, 2.0), 9)  # a trapezium of widths 4 and 8
    12.0
    """

    theta: float
    outlet: float
    height: float

    @classmethod
    def of(cls, table: Mapping[str, float] | None) -> Hopper | None:
        """The hopper of a scene's ``[hopper]`` table (None when the scene has none)."""
        if table is None:
            return None
        return cls(float(table["theta"]), float(table["outlet"]), float(table["height"]))

    @property
    def tan_half(self) -> float:
        return math.tan(math.radians(self.theta) / 2.0)

    def half_width(self, y: float) -> float:
        """Half the distance between the wall lines at height ``y``."""
        return self.outlet / 2.0 + y * self.tan_half

    def segments(self) -> list[Segment]:
        """The two walls, each starting at its lower end; ``lip`` puts the lowest wall disc
        outside the outlet edge, so that the gap between the discs is the outlet itself."""
        half = math.radians(self.theta) / 2.0
        rise = complex(math.sin(half), math.cos(half))  # along the right wall, upwards
        length = self.height / math.cos(half)
        right_a = complex(self.outlet / 2.0, 0.0)
        left_a = complex(-self.outlet / 2.0, 0.0)
        right_b = right_a + length * rise
        left_b = left_a + length * complex(-rise.real, rise.imag)
        # inward normals: the right wall's faces -x (and down), the left wall's faces +x
        right_side = complex(-math.cos(half), math.sin(half))
        left_side = complex(math.cos(half), math.sin(half))
        return [
            Segment(left_a, left_b, left_side, "left", lip=-1.0 + 0j),
            Segment(right_a, right_b, right_side, "right", lip=1.0 + 0j),
        ]

    def interior(self, margin: float) -> Callable[[np.ndarray], np.ndarray]:
        """A predicate: True for points inside the wedge, at least ``margin`` from both walls."""
        tan_half, cos_half = self.tan_half, math.cos(math.radians(self.theta) / 2.0)

        def inside(z: NDArray[np.complex128]) -> NDArray[np.bool_]:
            half_width = self.outlet / 2.0 + z.imag * tan_half
            return (np.abs(z.real) + margin / cos_half <= half_width) & (z.imag >= 0)

        return inside

    def box(self, y0: float, y1: float) -> tuple[float, float, float, float]:
        """The bounding box (x0, x1, y0, y1) of the wedge between heights y0 and y1."""
        x = self.half_width(y1)
        return (-x, x, y0, y1)

    def area(self, y0: float, y1: float, margin: float = 0.0) -> float:
        """Area of the wedge between heights y0 and y1, less a strip ``margin`` wide along
        each wall (the part a particle centre can reach)."""
        inset = margin / math.cos(math.radians(self.theta) / 2.0)
        w0 = max(self.half_width(y0) - inset, 0.0)
        w1 = max(self.half_width(y1) - inset, 0.0)
        return (w0 + w1) * (y1 - y0)


def outlet_gap(pos: np.ndarray, diam: np.ndarray) -> float:
    """The narrowest distance between the surfaces of discs left (x < 0) and right (x > 0)
    of the axis: a hopper's real outlet. NaN when one side has none."""
    left, right = pos.real < 0, pos.real > 0
    if not left.any() or not right.any():
        return math.nan
    lowest = 2000  # the outlet is at the bottom: the lowest discs of each side suffice
    sides = []
    for side in (left, right):
        p, d = pos[side], diam[side]
        keep = np.argsort(p.imag, kind="stable")[:lowest]
        sides.append((p[keep], d[keep]))
    (pl, dl), (pr, dr) = sides
    surface = np.abs(pl[:, None] - pr[None, :]) - 0.5 * (dl[:, None] + dr[None, :])
    return float(surface.min())


def segment_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The narrowest distance between the ends of line walls left and right of the axis."""
    ends = np.concatenate((a, b))
    left, right = ends[ends.real < 0], ends[ends.real > 0]
    if not len(left) or not len(right):
        return math.nan
    return float(np.abs(left[:, None] - right[None, :]).min())


# Random sequential placement of discs jams near 55 % of the area; past half it crawls.
FILL_LIMIT = 0.5


def place_random(
    rng: np.random.Generator,
    diameters: np.ndarray,
    box: tuple[float, float, float, float],
    inside: Callable[[np.ndarray], np.ndarray] | None = None,
    existing: tuple[np.ndarray, np.ndarray] | None = None,
    max_rounds: int = 2000,
    require_all: bool = True,
    time_limit: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Random sequential placement in rounds inside ``box`` = (x0, x1, y0, y1), overlapping
    neither each other nor the ``existing`` (positions, diameters). Returns the positions
    (complex) and the diameters in the same order, a permutation of ``diameters`` (or of a
    part of it when ``require_all`` is false); otherwise raises ValueError if not all fit
    within ``max_rounds`` rounds or ``time_limit`` seconds. ``progress(placed, total)`` is
    called after each round."""
    started = time.perf_counter()
    x0, x1, y0, y1 = box
    remaining = np.asarray(diameters, float)
    placed = np.empty(0, np.complex128)
    placed_d = np.empty(0)
    old_pos, old_d = existing if existing is not None else (placed, placed_d)
    dmax = max(float(remaining.max(initial=0.0)), float(old_d.max(initial=0.0)))
    old_tree = cKDTree(_xy(old_pos)) if len(old_pos) else None
    if len(remaining) == 0:
        return placed, placed_d
    for _ in range(max_rounds):
        batch = max(4 * len(remaining), 1024)  # the last few still get many tries
        cand = rng.uniform(x0, x1, batch) + 1j * rng.uniform(y0, y1, batch)
        if inside is not None:
            cand = cand[inside(cand)]
        cand = cand[: len(remaining)]
        d = remaining[: len(cand)]
        ok = np.ones(len(cand), bool)
        cand_tree = cKDTree(_xy(cand))
        for tree, pos, diam in ((old_tree, old_pos, old_d), (None, placed, placed_d)):
            if tree is None and len(pos):
                tree = cKDTree(_xy(pos))
            if tree is not None:
                near = tree.sparse_distance_matrix(cand_tree, dmax, output_type="ndarray")
                clash = near["v"] < 0.5 * (diam[near["i"]] + d[near["j"]])
                ok[near["j"][clash]] = False
        pairs = cand_tree.query_pairs(dmax, output_type="ndarray")
        if len(pairs):
            a, b = pairs[:, 0], pairs[:, 1]
            clash = np.abs(cand[a] - cand[b]) < 0.5 * (d[a] + d[b])
            ok[np.maximum(a, b)[clash]] = False
        placed = np.concatenate((placed, cand[ok]))
        placed_d = np.concatenate((placed_d, d[ok]))
        remaining = np.concatenate((d[~ok], remaining[len(cand) :]))
        if progress is not None:
            progress(len(placed), len(diameters))
        if len(remaining) == 0:
            return placed, placed_d
        if time_limit is not None and time.perf_counter() - started > time_limit:
            if not require_all:
                break
            raise ValueError(
                f"placed only {len(placed)} of {len(diameters)} particles in {time_limit:g} s"
            )
    if not require_all:
        return placed, placed_d
    raise ValueError(f"placed only {len(placed)} of {len(diameters)} particles without overlap")


def place_lattice(
    diameters: np.ndarray,
    box: tuple[float, float, float, float],
    inside: Callable[[np.ndarray], np.ndarray] | None = None,
    existing: tuple[np.ndarray, np.ndarray] | None = None,
    gap: float = 1e-3,
    squeeze: float = 0.0,
) -> np.ndarray:
    """Sites of a triangular lattice in ``box`` = (x0, x1, y0, y1), lowest rows first, one
    per diameter: spacing the largest diameter plus ``gap``, the first row resting on y0,
    every site ``inside`` and at least ``gap`` clear of the ``existing`` (positions,
    diameters). With ``squeeze``, neighbours in adjacent rows overlap by
    ``squeeze * depth^(2/3)`` at ``depth`` below the top row (Hertz contacts under the weight
    above), so that a pile starts near its static compression instead of falling onto
    itself by the sum of its overlaps. A dense pile at
    rest in one vectorised pass, where random placement would stop near half the area and
    take minutes for 10^5 particles. Raises ValueError when the box holds fewer sites.

    >>> sites = place_lattice(np.ones(3), (0.0, 10.0, 0.0, 10.0), gap=0.0)
    >>> np.round(sites, 3).tolist()
    [(1+0.5j), (2+0.5j), (3+0.5j)]
    """
    d = np.asarray(diameters, float)
    if len(d) == 0:
        return np.empty(0, np.complex128)
    step = float(d.max()) + gap
    overlap = np.zeros(int((box[3] - box[2]) / (0.8 * step)) + 1)  # more rows than fit
    sites, heights = _lattice(step, overlap, box, inside, existing, gap)
    for _ in range(2 if squeeze > 0 and len(sites) else 0):  # depths from the last pass's top
        top = sites[min(len(d), len(sites)) - 1].imag
        depth = np.maximum(top - heights, 0.0)
        overlap = gap + np.minimum(squeeze * depth ** (2.0 / 3.0), 0.1 * step)
        sites, heights = _lattice(step, overlap, box, inside, existing, gap)
    if len(sites) < len(d):
        raise ValueError(f"the lattice has {len(sites)} sites for {len(d)} particles")
    return sites[: len(d)]


def _lattice(
    step: float,
    overlap: np.ndarray,
    box: tuple[float, float, float, float],
    inside: Callable[[np.ndarray], np.ndarray] | None,
    existing: tuple[np.ndarray, np.ndarray] | None,
    gap: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows of a triangular lattice from y0 up, ``step`` apart along a row (columns centred
    on the box), row k+1 above row k by the rise at which neighbours in the two rows are
    ``step - overlap[k]`` apart. Returns the sites in the box, ``inside`` and clear of
    ``existing``, row by row, and the height of every row."""
    x0, x1, y0, y1 = box
    rise = np.sqrt((step - overlap) ** 2 - 0.25 * step * step)
    heights = y0 + 0.5 * step + np.concatenate(([0.0], np.cumsum(rise)[:-1]))
    rows = np.arange(np.count_nonzero(heights <= y1 - 0.5 * step))
    half = int(0.5 * (x1 - x0) / step) + 1
    cols = np.arange(-half, half + 1)
    x = 0.5 * (x0 + x1) + (cols[None, :] + 0.5 * (rows[:, None] % 2)) * step
    grid = x + 1j * heights[rows, None]
    ok = (grid.real >= x0 + 0.5 * step) & (grid.real <= x1 - 0.5 * step)
    if inside is not None:
        ok &= inside(grid)
    if existing is not None and len(existing[0]) and ok.any():
        pos, diam = existing
        where = np.flatnonzero(ok)
        near = cKDTree(_xy(pos)).sparse_distance_matrix(
            cKDTree(_xy(grid.ravel()[where])),
            0.5 * (step + float(np.max(diam))) + gap,
            output_type="ndarray",
        )
        clash = near["v"] < 0.5 * (step + diam[near["i"]]) + gap
        ok.ravel()[where[near["j"][clash]]] = False
    return grid[ok], heights


def _xy(z: np.ndarray) -> np.ndarray:
    return np.column_stack((z.real, z.imag))
