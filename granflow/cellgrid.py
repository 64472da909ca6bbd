"""A static cell grid over fixed discs: built once, queried at each rebuild by lookup.

Each square cell lists every disc within ``reach`` of any point of the cell, so the
candidates of a point are exactly its cell's list: no tree search over the walls per rebuild.
"""

from __future__ import annotations

import numpy as np


def expand(starts: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For runs (start, count), the run number and the flat index of each element."""
    total = int(counts.sum())
    run = np.repeat(np.arange(len(counts)), counts)
    offset = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    return run, np.repeat(starts, counts) + offset


class StaticDiscGrid:
    """Fixed discs (complex positions) binned into cells of side ``cell``."""

    def __init__(self, pos: np.ndarray, reach: float, cell: float = 0.5) -> None:
        self.cell = float(cell)
        self.reach = float(reach)
        margin = reach + cell
        self.x0 = float(pos.real.min()) - margin
        self.y0 = float(pos.imag.min()) - margin
        self.nx = int(np.ceil((pos.real.max() + margin - self.x0) / cell)) + 1
        self.ny = int(np.ceil((pos.imag.max() + margin - self.y0) / cell)) + 1
        span = int(np.ceil(reach / cell)) + 1
        offsets = np.arange(-span, span + 1)
        ox, oy = (a.ravel() for a in np.meshgrid(offsets, offsets))
        cx = np.floor((pos.real - self.x0) / cell).astype(np.int64)[:, None] + ox
        cy = np.floor((pos.imag - self.y0) / cell).astype(np.int64)[:, None] + oy
        disc = np.broadcast_to(np.arange(len(pos))[:, None], cx.shape)
        left, bottom = self.x0 + cx * cell, self.y0 + cy * cell
        dx = np.maximum(np.maximum(left - pos.real[:, None], pos.real[:, None] - left - cell), 0)
        dy = np.maximum(
            np.maximum(bottom - pos.imag[:, None], pos.imag[:, None] - bottom - cell), 0
        )
        keep = (dx * dx + dy * dy <= reach * reach) & (cx >= 0) & (cy >= 0)
        keep &= (cx < self.nx) & (cy < self.ny)
        cell_id = (cy * self.nx + cx)[keep]
        order = np.argsort(cell_id, kind="stable")
        self.discs = disc[keep][order]
        self.counts = np.bincount(cell_id, minlength=self.nx * self.ny)
        self.starts = np.cumsum(self.counts) - self.counts

    def candidates(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point index, disc index) of every disc that may lie within ``reach``."""
        cx = np.floor((points.real - self.x0) / self.cell).astype(np.int64)
        cy = np.floor((points.imag - self.y0) / self.cell).astype(np.int64)
        inside = np.flatnonzero((cx >= 0) & (cy >= 0) & (cx < self.nx) & (cy < self.ny))
        cells = cy[inside] * self.nx + cx[inside]
        run, flat = expand(self.starts[cells], self.counts[cells])
        return inside[run], self.discs[flat]


def z_order(pos: np.ndarray, cell: float) -> np.ndarray:
    """The permutation that sorts points (complex) along a Z-order (Morton) curve over
    square cells of side ``cell``: points near each other in the plane end up near each
    other in the order, whichever way they lie, so gathers over neighbours stay in cache.

    >>> z_order(np.array([1 + 1j, 0j, 1 + 0j, 1j]), 1.0).tolist()  # (0,0) (1,0) (0,1) (1,1)
    [1, 2, 3, 0]
    """
    codes = np.zeros(len(pos), np.uint64)
    for shift, axis in ((0, pos.real), (1, pos.imag)):
        if not len(pos):
            break
        k = np.clip((axis - axis.min()) / cell, 0, 0xFFFF).astype(np.uint64)
        for step, mask in _SPREAD:  # 16 bits to the even bits of 32
            k = (k | (k << np.uint64(step))) & np.uint64(mask)
        codes |= k << np.uint64(shift)
    return np.argsort(codes, kind="stable")


_SPREAD = ((8, 0x00FF00FF), (4, 0x0F0F0F0F), (2, 0x33333333), (1, 0x55555555))
