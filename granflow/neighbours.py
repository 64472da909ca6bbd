"""The Verlet-list bookkeeping: when the contact lists must be rebuilt, and the rebuild.

The contact groups (``granflow.contacts``) hold the lists and their history; this object
owns what decides their rebuild (the skin, the positions at the last rebuild, a flag for
changes that force one) and counts rebuilds, as JAX MD's ``partition.NeighborList`` keeps
its reference positions. Whoever needs the decision asks it; the checkpoint asks it for its
state.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .cellgrid import z_order
from .state import ParticleState

SORT_FROM = 50_000  # particles; see docs/performance.md for the measurement

if TYPE_CHECKING:
    from .contacts import ContactBatch


class NeighbourList:
    """Rebuild when some particle has moved more than half the ``skin`` since the last
    rebuild, or when particles or walls changed (``invalidate``)."""

    def __init__(self, skin: float, sort_from: int = SORT_FROM) -> None:
        self.skin = skin
        self.sort_from = sort_from
        self.reference = np.empty(0, np.complex128)  # positions at the last rebuild
        self.stale = True  # the lists no longer match the particles or walls
        self.rebuilds = 0

    def invalidate(self) -> None:
        """Particles were inserted or walls changed: rebuild before the next forces."""
        self.stale = True

    def needs_rebuild(self, state: ParticleState) -> bool:
        """True when the lists can have missed a contact."""
        if self.stale:
            return True
        if state.n == 0:
            return False
        moved = np.subtract(state.pos, self.reference, out=state.scratch("neighbours.moved"))
        return bool(
            np.abs(moved, out=state.scratch("neighbours.dist", np.float64)).max() > 0.5 * self.skin
        )

    def rebuild(self, state: ParticleState, groups: Sequence[ContactBatch]) -> None:
        """Compact away discharged particles and rebuild every group's list. From
        ``sort_from`` particles on, the particles are first put in Z order and the lists
        built in memory order, so that the step's gathers and scatter stay in cache."""
        state.compact()
        in_memory_order = state.n >= self.sort_from
        if in_memory_order:
            state.reorder(z_order(state.pos, float(state.diam.max())))
        for group in groups:
            group.rebuild(state, self.skin, in_memory_order)
        self.reference = state.pos.copy()
        self.stale = False
        self.rebuilds += 1

    def near(self, state: ParticleState, lo: complex, hi: complex, reach: float) -> np.ndarray:
        """Indices of the particles whose position at the last rebuild lies within ``reach``
        of the rectangle from ``lo`` to ``hi`` (corners), and of those inserted since."""
        offset = self.reference - 0.5 * (lo + hi)
        half = 0.5 * (hi - lo)
        inside = np.abs(offset.real) <= half.real + reach
        inside &= np.abs(offset.imag) <= half.imag + reach
        near = inside.nonzero()[0]
        added = len(self.reference) < state.n
        return np.concatenate((near, np.arange(len(self.reference), state.n))) if added else near

    def parked(self, state: ParticleState, index: np.ndarray) -> None:
        """The particles at ``index`` were moved out of reach on purpose (discharged): they
        count as not having moved, so that parking them forces no rebuild."""
        if len(self.reference) == state.n:
            self.reference[index] = state.pos[index]

    def checkpoint_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(JSON-able fields, arrays) a checkpoint keeps."""
        return {"stale": self.stale, "rebuilds": self.rebuilds}, {"reference": self.reference}

    def restore_state(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``checkpoint_state``."""
        self.stale = bool(meta["stale"])
        self.rebuilds = int(meta["rebuilds"])
        self.reference = arrays["reference"].copy()
