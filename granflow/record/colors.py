"""Particle colours: by speed on a robust scale, by local density or by spin (a run with
rotation), viridis-like, and the texts that name the ends of the scale. No recording format
in here."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .model import Frame

COLOR_MODES = ("speed", "density", "spin")
# Neighbours counted for the density colouring: centres closer than this many mean
# diameters of the pair. In a hexagonal packing that is the first shell only (6).
NEIGHBOUR_RANGE = 1.5
DENSITY_FULL = 6.0
# The speed colour scale runs between these percentiles of the frame's speeds.
SPEED_PERCENTILES = (5.0, 95.0)
# Viridis, sampled at five points: dark (slow, loose) to bright (fast, dense).
_CMAP_AT = np.linspace(0.0, 1.0, 5)
_CMAP_RGB = np.array(
    [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], np.float64
)


# -- colours --------------------------------------------------------------------------------
def colormap(values: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 colours for ``values`` in [0, 1] (clipped, NaN as 0), viridis-like."""
    v = np.clip(np.asarray(values, np.float64), 0.0, 1.0)  # a new array; infinities clipped
    np.copyto(v, 0.0, where=np.isnan(v))
    rgb = np.empty((len(v), 3))
    for c in range(3):
        rgb[:, c] = np.interp(v, _CMAP_AT, _CMAP_RGB[:, c])
    return np.rint(rgb, out=rgb).astype(np.uint8)


def neighbour_counts(
    pos: np.ndarray, diam: np.ndarray, factor: float = NEIGHBOUR_RANGE
) -> np.ndarray:
    """For each particle, how many other particles have their centre within
    ``factor * (d_i + d_j) / 2`` of its own (wall discs are not counted)."""
    n = len(pos)
    counts = np.zeros(n, np.int64)
    if n < 2:
        return counts
    xy = np.column_stack((pos.real, pos.imag))
    pairs = cKDTree(xy).query_pairs(factor * float(diam.max()), output_type="ndarray")
    if len(pairs) == 0:
        return counts
    i, j = pairs[:, 0], pairs[:, 1]
    near = np.abs(pos[i] - pos[j]) < 0.5 * factor * (diam[i] + diam[j])
    return np.bincount(i[near], minlength=n) + np.bincount(j[near], minlength=n)


def spin(frame: Frame) -> np.ndarray:
    """The frame's angular velocities: zero where its run has no rotation."""
    return np.zeros(len(frame.ids)) if frame.omega is None else np.asarray(frame.omega)


def color_range(
    frame: Frame, color_by: str = "speed", speed_scale: float | None = None
) -> tuple[float, float]:
    """The values at the dark and the bright end of the colour scale for ``frame``: for
    speed the 5th and 95th percentiles of its speeds (or 0 and ``speed_scale`` when given),
    for density 0 and 6 neighbours, for spin -s and s, s the 95th percentile of ``|omega|``
    (clockwise dark, counter-clockwise bright)."""
    if color_by == "density":
        return 0.0, DENSITY_FULL
    if color_by == "spin":
        omega = np.abs(spin(frame))
        s = float(np.percentile(omega, SPEED_PERCENTILES[1])) if len(omega) else 0.0
        return -s, s
    if color_by != "speed":
        raise ValueError(f"color_by must be one of {COLOR_MODES}, got {color_by!r}")
    if speed_scale is not None:
        return 0.0, float(speed_scale)
    speed = np.abs(np.asarray(frame.vel))
    if len(speed) == 0:
        return 0.0, 0.0
    low, high = np.percentile(speed, SPEED_PERCENTILES)
    return float(low), float(high)


def particle_colors(
    frame: Frame,
    color_by: str = "speed",
    speed_scale: float | None = None,
    scale: tuple[float, float] | None = None,
) -> np.ndarray:
    """(N, 3) uint8 colours: by speed or by neighbour count, on ``color_range`` (``scale``,
    where the caller has it already)."""
    low, high = color_range(frame, color_by, speed_scale) if scale is None else scale
    if color_by == "speed":
        values = np.abs(np.asarray(frame.vel))
    elif color_by == "spin":
        values = spin(frame)
    else:
        values = neighbour_counts(frame.pos, frame.diam)
    span = high - low
    return colormap((values - low) / span if span > 0 else np.zeros(len(values)))


def legend_labels(
    low: float, high: float, color_by: str, units: str, fixed: bool = False
) -> list[str]:
    """The texts at the bright (top) and the dark (bottom) end of the colour bar."""
    if color_by == "density":
        return [f"{high:g} neighbours", f"{low:g} neighbours"]
    if color_by == "spin":
        return [f"omega {high:.3g} rad/s", f"omega {low:.3g} rad/s"]
    unit = "m/s" if units == "si" else "d0/s"
    if fixed:
        return [f"|v| {high:.3g} {unit}", f"|v| {low:.3g} {unit}"]
    top, bottom = (f"p{p:g}" for p in reversed(SPEED_PERCENTILES))
    return [f"|v| {top}: {high:.3g} {unit}", f"|v| {bottom}: {low:.3g} {unit}"]
