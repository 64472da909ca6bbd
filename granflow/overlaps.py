"""Overlaps that explicit particles (``particles.positions``) start with.

An overlap present at step 0 is not something a smaller time step can cure: the contact
pushes the pair apart with the energy it stores, and past ``stability.max_overlap`` the run
stops at once whatever dt is. So explicit particles that overlap each other are refused
unless ``particles.start_overlap`` allows it (a pile started compressed on purpose). A
particle pressed into a wall (a disc resting on a floor at its static overlap is common) is
warned of, and refused only past ``stability.max_overlap``. Random and lattice placement make
their own positions and are not checked here: random places never overlap, and a lattice's
``squeeze`` is deliberate.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from .errors import SceneError
from .interfaces import WallSet
from .numbers import apart

START_OVERLAP = 1e-9  # the default particles.start_overlap: rounding, not an overlap


def check_start(
    table: dict[str, Any], pos: np.ndarray, diam: np.ndarray, walls: WallSet, max_overlap: float
) -> None:
    """The overlaps of the explicit particles of ``table`` (the scene's ``[particles]``),
    with each other and with ``walls``, against ``particles.start_overlap`` and
    ``stability.max_overlap``."""
    allowed = float(table.get("start_overlap", START_OVERLAP))
    check_allowed(allowed, max_overlap)
    check_particles(table["positions"], pos, diam, allowed)
    if len(diam):
        mean = float(diam.mean())
        check_walls(table["positions"], pos, diam, walls, allowed, max_overlap, mean)


def pair_overlaps(pos: np.ndarray, diam: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every overlapping pair (i < j) with its overlap as a share of the pair's mean
    diameter, largest first: a cKDTree pair query within the largest diameter."""
    if len(pos) < 2:
        empty = np.empty(0, np.intp)
        return empty, empty, np.empty(0)
    pairs = cKDTree(_xy(pos)).query_pairs(float(diam.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    reach = 0.5 * (diam[i] + diam[j])
    share = (reach - np.abs(pos[j] - pos[i])) / reach
    touching = share > 0.0
    i, j, share = i[touching], j[touching], share[touching]
    order = np.lexsort((j, i, -share))
    return i[order], j[order], share[order]


def check_particles(
    positions: Sequence[Sequence[float]], pos: np.ndarray, diam: np.ndarray, allowed: float
) -> None:
    """Refuse (SceneError on ``particles.positions``) pairs overlapping by more than
    ``allowed`` of their mean diameter, naming the largest."""
    i, j, share = pair_overlaps(pos, diam)
    over = share > allowed
    if not over.any():
        return
    a, b, worst = int(i[0]), int(j[0]), float(share[0])
    dist = abs(complex(pos[b] - pos[a]))
    where = "they are at the same place" if dist == 0.0 else f"centres {dist:.6g} apart"
    more = int(over.sum()) - 1
    shown, limit = apart(worst, allowed)
    raise SceneError(
        "particles.positions",
        [positions[a], positions[b]],
        f"particles {a} and {b} overlap by {shown} of their mean diameter at the start "
        f"({where}, diameters {diam[a]:g} and {diam[b]:g})"
        + (f", and {more} more pairs overlap" if more else "")
        + f"; particles.start_overlap = {limit} allows less (raise it for a pile "
        "started compressed on purpose)",
    )


def check_allowed(allowed: float, max_overlap: float) -> None:
    """A start overlap the in-run overlap check would stop at step 0 is refused up front."""
    if allowed >= max_overlap:
        raise SceneError(
            "particles.start_overlap",
            allowed,
            f"must be below stability.max_overlap = {max_overlap:g}, which would stop the "
            "run at step 0",
        )


def wall_overlaps(
    pos: np.ndarray, diam: np.ndarray, walls: WallSet
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every overlap of a particle with a wall: (particle, wall, depth), largest first, the
    wall numbered as ``walls.disc_pos`` then ``walls.seg_a``. Wall discs by one cKDTree
    query; segments by the closest point of each (the line contacts' own geometry)."""
    parts, walls_of, depths = [], [], []
    if len(pos) and len(walls.disc_pos):
        reach = 0.5 * float(diam.max() + walls.disc_diam.max())
        near = cKDTree(_xy(pos)).sparse_distance_matrix(
            cKDTree(_xy(walls.disc_pos)), reach, output_type="ndarray"
        )
        i, k = near["i"].astype(np.intp), near["j"].astype(np.intp)
        parts.append(i)
        walls_of.append(k)
        depths.append(0.5 * (diam[i] + walls.disc_diam[k]) - near["v"])
    if len(pos) and len(walls.seg_a):
        a, ab = walls.seg_a[None, :], (walls.seg_b - walls.seg_a)[None, :]
        p = pos[:, None]
        u = np.clip(((p - a) * ab.conj()).real / np.abs(ab) ** 2, 0.0, 1.0)
        depth = 0.5 * diam[:, None] - np.abs(a + u * ab - p)
        i, k = np.nonzero(depth > 0.0)
        parts.append(i)
        walls_of.append(k + len(walls.disc_pos))
        depths.append(depth[i, k])
    if not parts:
        empty = np.empty(0, np.intp)
        return empty, empty, np.empty(0)
    i, k, depth = (np.concatenate(x) for x in (parts, walls_of, depths))
    touching = depth > 0.0
    i, k, depth = i[touching], k[touching], depth[touching]
    order = np.lexsort((k, i, -depth))
    return i[order], k[order], depth[order]


def check_walls(
    positions: Sequence[Sequence[float]],
    pos: np.ndarray,
    diam: np.ndarray,
    walls: WallSet,
    allowed: float,
    max_overlap: float,
    mean_diameter: float,
) -> None:
    """Warn of particles pressed into a wall by more than ``allowed`` of the mean diameter;
    refuse (SceneError on ``particles.positions``) one past ``max_overlap`` of it, which the
    in-run overlap check would stop at step 0."""
    i, k, depth = wall_overlaps(pos, diam, walls)
    share = depth / mean_diameter
    over = share > allowed
    if not over.any():
        return
    a, worst = int(i[0]), float(share[0])
    n_discs = len(walls.disc_pos)
    if k[0] < n_discs:
        at = complex(walls.disc_pos[k[0]])
        wall = f"wall disc {k[0]} (at [{at.real:.6g}, {at.imag:.6g}])"
    else:
        wall = f"wall segment {k[0] - n_discs}"
    more = int(over.sum()) - 1
    shown, limit = apart(worst, max_overlap if worst > max_overlap else allowed)
    found = f"particle {a} overlaps {wall} by {shown} of a diameter at the start" + (
        f", and {more} more particle-wall overlaps" if more else ""
    )
    if worst > max_overlap:
        raise SceneError(
            "particles.positions",
            positions[a],
            f"{found}, past stability.max_overlap = {limit}: every run would stop at step 0",
        )
    warnings.warn(
        f"particles.positions: {found}, more than particles.start_overlap = {limit} "
        "allows; the wall pushes it off with the energy the overlap stores",
        RuntimeWarning,
        stacklevel=2,
    )


def _xy(z: np.ndarray) -> np.ndarray:
    return np.column_stack((z.real, z.imag))
