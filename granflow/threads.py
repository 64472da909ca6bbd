"""Big contact groups worked in chunks by a thread pool.

numpy's ufuncs and ``take`` release the GIL on large arrays, so threads can share one step.
The per-contact work of a step (geometry, force laws, friction switches, pair forces) is
elementwise: a chunk is a slice of the group's arrays, worked with the same operations into
slices of the same work arrays, so a chunked step gives the same bits as an unchunked one
whatever the number of threads. The scatter onto particles, a sum whose order matters,
stays on the calling thread. Small groups are worked whole: below ``thread_from`` contacts
the pool's hand-offs cost more than a second core gives.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeGuard

import numpy as np

from .contacts import ContactBatch, PairContacts
from .interfaces import ForceLaw
from .state import ParticleState

THREAD_FROM = 50_000  # contacts; see docs/performance.md for the measurement


class ContactChunk(PairContacts):
    """Contacts ``a`` to ``b`` of ``group`` as a group of their own: views of the group's
    per-contact arrays, history and work arrays, updated and worked by the group's methods
    (never rebuilt: the list is the group's)."""

    def __init__(self, group: PairContacts, a: int, b: int) -> None:
        self.group, self.a, self.b = group, a, b
        self.history_columns = group.history_columns
        self.dt = group.dt
        self.spin = group.spin
        if group.spin:
            self.r_i, self.r_j = group.r_i[a:b], group.r_j[a:b]
        self.real, self.complex = group.real, group.complex
        self.size = b - a
        self.keys = group.keys
        self.history = {name: col[a:b] for name, col in group.history.items()}
        self.friction = None if group.friction is None else group.friction[a:b]
        self.rolling = group.rolling
        self._hold(group.fn[a:b], group.ft[a:b], group.tr[a:b] if group.rolling else None)
        for name in group.chunk_fields:
            setattr(self, name, getattr(group, name)[a:b])

    def scratch(self, name: str, dtype: type | None = None) -> np.ndarray:
        return self.group.scratch(name, dtype)[self.a : self.b]

    def work(self, state: ParticleState, laws: Sequence[ForceLaw]) -> float:
        """Geometry, forces and pair forces of this chunk; returns its largest overlap."""
        self.update(state)
        self.apply_laws(laws)
        self.pair_forces()
        return float(self.xi.max()) if self.size else 0.0


class ChunkPool:
    """A pool of ``threads`` threads that works contact groups of at least ``thread_from``
    contacts in that many chunks (the calling thread takes one)."""

    def __init__(self, threads: int, thread_from: int = THREAD_FROM) -> None:
        self.threads = threads
        self.thread_from = thread_from
        self._pool = ThreadPoolExecutor(threads - 1, thread_name_prefix="granflow")

    def takes(self, group: ContactBatch) -> TypeGuard[PairContacts]:
        """True for a group this pool should work: big enough, and chunkable (pairs)."""
        return group.size >= self.thread_from and isinstance(group, PairContacts)

    def forces(
        self, group: PairContacts, state: ParticleState, laws: Sequence[ForceLaw]
    ) -> tuple[float, np.ndarray]:
        """Work ``group`` in chunks; returns its largest overlap and the per-particle sums
        of its pair forces."""
        edges = np.linspace(0, group.size, self.threads + 1).astype(int)
        chunks = [ContactChunk(group, a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
        pending = [self._pool.submit(chunk.work, state, laws) for chunk in chunks[1:]]
        peaks = [chunks[0].work(state, laws)] + [p.result() for p in pending]
        group.adopt_chunks()
        return max(peaks), group.incidence.sum(group.scratch("core.f", group.complex))

    def close(self) -> None:
        """Stop the threads."""
        self._pool.shutdown()
