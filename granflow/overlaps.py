"""Overlaps that explicit particles (``particles.positions``) start with.

An overlap present at step 0 is not something a smaller time step can cure: the contact
pushes the pair apart with the energy it stores, and past ``stability.max_overlap`` the run
stops at once whatever dt is. So explicit particles that overlap each other are refused
unless ``particles.start_overlap`` allows it (a pile started compressed on purpose). Random
and lattice placement make their own positions and are not checked here: random places never
overlap, and a lattice's ``squeeze`` is deliberate.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .errors import SceneError

START_OVERLAP = 1e-9  # the default particles.start_overlap: rounding, not an overlap


def pair_overlaps(pos: np.ndarray, diam: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every overlapping pair (i < j) with its overlap as a share of the pair's mean
    diameter, largest first: a cKDTree pair query within the largest diameter."""
    if len(pos) < 2:
        empty = np.empty(0, np.intp)
        return empty, empty, np.empty(0)
    xy = np.column_stack((pos.real, pos.imag))
    pairs = cKDTree(xy).query_pairs(float(diam.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    reach = 0.5 * (diam[i] + diam[j])
    share = (reach - np.abs(pos[j] - pos[i])) / reach
    touching = share > 0.0
    i, j, share = i[touching], j[touching], share[touching]
    order = np.lexsort((j, i, -share))
    return i[order], j[order], share[order]


def check_particles(positions: list, pos: np.ndarray, diam: np.ndarray, allowed: float) -> None:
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
    raise SceneError(
        "particles.positions",
        [positions[a], positions[b]],
        f"particles {a} and {b} overlap by {worst:.3g} of their mean diameter at the start "
        f"({where}, diameters {diam[a]:g} and {diam[b]:g})"
        + (f", and {more} more pairs overlap" if more else "")
        + f"; particles.start_overlap = {allowed:g} allows less (raise it for a pile "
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
