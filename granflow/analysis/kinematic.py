"""The material's speed on the axis and the kinematic-wave speed of its flux-density relation.

The density observer records box counts only, so the speed of the material at each height
comes from the recorded particle frames: in each box of the axis column and each frame, the
count n of particle centres and their flux q = sum of vy (n times their mean speed). The
material's speed at a height is sum q / sum n over the frames. Kinematic-wave theory
(Lighthill & Whitham) gives the speed at which density disturbances travel as
c = dq/drho = v + rho dv/drho; at each height c is the slope of q against n over the frames
(least squares), the local flux-density relation of the run itself: c = v where the speed
does not depend on the density, and c > v (slower, or up) where denser means slower.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..record.model import Frame
from .density import BoxGrid


@dataclass(frozen=True)
class AxisFlow:
    """Per box of the axis column, over the frames: the material's mean vertical ``speed``
    (d0/s, < 0 down) and its standard error ``speed_sem`` (particle samples taken as
    independent: a lower bound), the kinematic-wave speed ``kinematic`` (the slope of flux
    against count) and its standard error; NaN where a box saw too little. ``samples``:
    particle centres seen per box; ``frames``: how many frames."""

    speed: np.ndarray
    speed_sem: np.ndarray
    kinematic: np.ndarray
    kinematic_sem: np.ndarray
    samples: np.ndarray
    frames: int


def box_flux(frames: Iterable[Frame], grid: BoxGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(count, flux, sum of vy squared), each (frames, ny), of a one-column ``grid``."""
    pos, vel, label = [], [], []
    for k, frame in enumerate(frames):  # a loop over recorded frames, each whole-array
        pos.append(frame.pos)
        vel.append(frame.vel.imag)
        label.append(np.full(len(frame.pos), k))
    ny, n_frames = grid.ny, len(pos)
    if not n_frames:
        empty = np.zeros((0, ny))
        return empty, empty, empty
    p, vy, f = np.concatenate(pos), np.concatenate(vel), np.concatenate(label)
    col = np.floor((p.real - grid.x0) / grid.box)
    row = np.floor((p.imag - grid.y0) / grid.box)
    ok = (col == 0) & (row >= 0) & (row < ny) & np.isfinite(vy)
    cell = f[ok] * ny + row[ok].astype(np.intp)
    size = n_frames * ny

    def total(weights: np.ndarray | None) -> np.ndarray:
        return np.bincount(cell, weights, size).reshape(n_frames, ny).astype(float)

    return total(None), total(vy[ok]), total(vy[ok] ** 2)


def kinematic_speed(count: np.ndarray, flux: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(slope, its standard error) of ``flux`` against ``count`` per column (frames x
    heights): dq/drho at each height; NaN with fewer than 3 frames or no spread in count."""
    n = np.asarray(count, float)
    q = np.asarray(flux, float)
    m = len(n)
    dn = n - n.mean(axis=0)
    dq = q - q.mean(axis=0)
    s_nn = np.sum(dn * dn, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = np.sum(dn * dq, axis=0) / s_nn
        residual = np.sum((dq - slope * dn) ** 2, axis=0) / (m - 2)
        sem = np.sqrt(residual / s_nn)
    bad = (s_nn <= 0) | (m < 3)
    return np.where(bad, np.nan, slope), np.where(bad, np.nan, sem)


def axis_flow(frames: Iterable[Frame], grid: BoxGrid) -> AxisFlow:
    """The material's speed and the kinematic-wave speed in each box of ``grid``."""
    count, flux, squares = box_flux(frames, grid)
    n = count.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = flux.sum(axis=0) / n
        var = (squares.sum(axis=0) - n * speed**2) / (n - 1)
        sem = np.sqrt(np.maximum(var, 0.0) / n)
    speed = np.where(n > 0, speed, np.nan)
    sem = np.where(n > 1, sem, np.nan)
    c, c_sem = kinematic_speed(count, flux)
    return AxisFlow(speed, sem, c, c_sem, n.astype(int), len(count))
