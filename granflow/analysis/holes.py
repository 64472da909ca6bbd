"""Holes in the space-time density along the axis: low-density regions tracked over windows
and heights, each with its speed in the lab and against the material at its heights, its
lifetime and how its depth changes with height.

The density (windows x heights) is smoothed in time (``smooth_s``) and taken as a relative
dip, 1 - rho / baseline, against a moving median per height (``baseline_s`` long), so that
a trend or a step (the fill's surface passing, the end of the initial fall) is no hole, and
windows whose baseline is below ``sparse`` of the row's median hold none. A window of a row
belongs to a hole where the dip reaches ``edge``; touching such windows (in time, height or
diagonally) form one region, and a region is a hole where its core, the windows whose dip
reaches ``core``, spans ``min_rows`` heights. Its time at each height is the mean time of
its core there, weighted by the dip beyond ``core``; a straight line of time against height
gives its speed. The thresholds are fractions of the local density, the same whatever the
noise: particle-scale noise carried by the flow makes regions too, and those move with the
material (a relative speed near zero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class Holes:
    """One entry per hole, each an array: ``lab_speed`` and ``relative_speed`` (d0/s, > 0
    upwards; the relative one against the material's speed over the hole's heights, their
    harmonic mean),
    ``lifetime`` (s, first to last window), ``attenuation`` (change of the relative depth
    per d0 of height, < 0: shallower higher up), ``rows`` (heights its core spans), and its
    line: through (``time``, ``height``), the means over its core's heights, from
    ``bottom`` to ``top``, the lowest and highest of them."""

    lab_speed: np.ndarray
    relative_speed: np.ndarray
    lifetime: np.ndarray
    attenuation: np.ndarray
    rows: np.ndarray
    time: np.ndarray
    height: np.ndarray
    bottom: np.ndarray
    top: np.ndarray

    def __len__(self) -> int:
        return len(self.lab_speed)


def relative_dip(
    t: np.ndarray, axis: np.ndarray, baseline_s: float, smooth_s: float, sparse: float
) -> tuple[np.ndarray, np.ndarray]:
    """(dip, bulk): the relative dip 1 - rho / baseline of ``axis`` (windows, heights)
    smoothed in time by a Gaussian of ``smooth_s``, against each row's moving median over
    ``baseline_s`` (a median follows a step, such as the end of the initial fall, where a
    mean would make a dip of it); ``bulk`` is False, and the dip 0, where the baseline is
    below ``sparse`` of the row's median density (no bulk there yet, or no longer: the
    initial fall, the fill's surface)."""
    step = float(np.median(np.diff(t)))
    x = ndimage.gaussian_filter1d(np.asarray(axis, float), smooth_s / step, axis=0, mode="nearest")
    size = max(1, int(round(baseline_s / step)))
    base = ndimage.median_filter(x, size=(size, 1), mode="nearest")
    bulk = base > sparse * np.median(x, axis=0)
    return np.where(bulk, 1.0 - x / np.where(bulk, base, 1.0), 0.0), bulk


def pattern_contrast(
    t: np.ndarray,
    axis: np.ndarray,
    *,
    baseline_s: float = 2.0,
    smooth_s: float = 0.1,
    sparse: float = 0.5,
) -> float | None:
    """The contrast of the density patterns: the root mean square of the relative dip (the
    same field the holes are found in, dense and dilute windows alike) over the windows and
    heights of ``axis`` that hold bulk; None where none does. A flow of uniform density
    gives the particle-scale noise alone that survives the ``smooth_s`` smoothing."""
    if len(t) < 2:
        return None
    dip, bulk = relative_dip(t, axis, baseline_s, smooth_s, sparse)
    return float(np.sqrt(np.mean(dip[bulk] ** 2))) if bulk.any() else None


def detect_holes(
    t: np.ndarray,
    heights: np.ndarray,
    axis: np.ndarray,
    material: np.ndarray,
    *,
    edge: float = 0.15,
    core: float = 0.3,
    min_rows: int = 3,
    baseline_s: float = 2.0,
    smooth_s: float = 0.1,
    sparse: float = 0.5,
) -> Holes:
    """The holes of ``axis`` (windows x heights, lowest row first) sampled at times ``t``
    and ``heights``, with ``material`` the material's speed at each height (d0/s, < 0
    down; NaN where unknown: a hole's relative speed averages the known ones)."""
    t = np.asarray(t, float)
    h = np.asarray(heights, float)
    dip = relative_dip(t, axis, baseline_s, smooth_s, sparse)[0]
    labels, n = ndimage.label(dip >= edge, structure=np.ones((3, 3), int))
    n_rows = len(h)
    rows = np.broadcast_to(np.arange(n_rows), labels.shape)
    inside = labels > 0
    lab, row = labels[inside] - 1, rows[inside]
    weight = np.maximum(dip[inside] - core, 0.0)  # only its core places it
    cell = lab * n_rows + row  # one (hole, row) pair
    size = n * n_rows
    w_sum = np.bincount(cell, weight, size)
    t_row = np.bincount(cell, weight * np.broadcast_to(t[:, None], dip.shape)[inside], size)
    present = w_sum > 0
    t_row = np.divide(t_row, w_sum, out=np.zeros(size), where=present)
    depth = np.zeros(size)
    np.maximum.at(depth, cell, dip[inside])
    t_first = np.full(n, np.inf)
    np.minimum.at(t_first, lab, np.broadcast_to(t[:, None], dip.shape)[inside])
    t_last = np.full(n, -np.inf)
    np.maximum.at(t_last, lab, np.broadcast_to(t[:, None], dip.shape)[inside])

    # straight lines through each hole's rows: time against height, depth against height
    hole, r = np.divmod(np.flatnonzero(present), n_rows)
    hh, tt, dd = h[r], t_row[hole * n_rows + r], depth[hole * n_rows + r]
    count = np.bincount(hole, minlength=n).astype(float)
    safe = np.maximum(count, 1.0)
    h_mean = np.bincount(hole, hh, n) / safe
    dh = hh - h_mean[hole]
    s_hh = np.bincount(hole, dh * dh, n)
    s_ht = np.bincount(hole, dh * tt, n)
    s_hd = np.bincount(hole, dh * dd, n)
    # the material's speed over the hole's rows as its line sees it: the harmonic mean
    # (time per distance averages), so that noise carried by the flow moves at exactly it
    with np.errstate(divide="ignore", invalid="ignore"):
        slowness_v = 1.0 / np.asarray(material, float)[r]
        known = np.isfinite(slowness_v)
        n_known = np.bincount(hole, known.astype(float), n)
        v_mean = n_known / np.bincount(hole, np.where(known, slowness_v, 0.0), n)
    v_mean[n_known == 0] = np.nan
    h_low, h_high = np.full(n, np.inf), np.full(n, -np.inf)
    np.minimum.at(h_low, hole, hh)
    np.maximum.at(h_high, hole, hh)
    t_mean = np.bincount(hole, tt, n) / safe
    keep = (count >= min_rows) & (s_hh > 0)
    slowness = s_ht[keep] / s_hh[keep]  # s per d0
    with np.errstate(divide="ignore"):
        lab_speed = np.where(slowness != 0, 1.0 / slowness, np.inf)
    return Holes(
        lab_speed=lab_speed,
        relative_speed=lab_speed - v_mean[keep],
        lifetime=(t_last - t_first)[keep],
        attenuation=s_hd[keep] / s_hh[keep],
        rows=count[keep].astype(int),
        time=t_mean[keep],
        height=h_mean[keep],
        bottom=h_low[keep],
        top=h_high[keep],
    )


@dataclass(frozen=True)
class HoleSummary:
    """The holes of a run in a few numbers: medians (with the standard error of a median,
    1.2533 s / sqrt n) and means (s / sqrt n) of the finite speeds, the shares moving up."""

    count: int
    lab_speed_median: float
    lab_speed_median_sem: float
    lab_speed_mean: float
    lab_speed_mean_sem: float
    relative_speed_median: float
    relative_speed_median_sem: float
    relative_speed_mean: float
    relative_speed_mean_sem: float
    up_relative_share: float
    up_lab_share: float
    lifetime_median: float
    attenuation_median: float
    attenuated_share: float


def _centre(values: np.ndarray) -> tuple[float, float, float, float]:
    """(median, its standard error, mean, its standard error) of the finite ``values``."""
    x = values[np.isfinite(values)]
    if len(x) < 2:
        only = float(x[0]) if len(x) else math.nan
        return only, math.nan, only, math.nan
    sem = float(x.std(ddof=1) / math.sqrt(len(x)))
    return float(np.median(x)), 1.2533 * sem, float(x.mean()), sem


def summarise(holes: Holes) -> HoleSummary:
    """The summary of ``holes`` (NaN for what no hole gives)."""
    lab = _centre(holes.lab_speed)
    rel = _centre(holes.relative_speed)
    n = len(holes)
    known = np.isfinite(holes.relative_speed)

    def share(mask: np.ndarray, of: np.ndarray) -> float:
        return float(mask[of].mean()) if of.any() else math.nan

    return HoleSummary(
        n,
        *lab,
        *rel,
        up_relative_share=share(holes.relative_speed > 0, known),
        up_lab_share=share(holes.lab_speed > 0, np.ones(n, bool)),
        lifetime_median=float(np.median(holes.lifetime)) if n else math.nan,
        attenuation_median=float(np.median(holes.attenuation)) if n else math.nan,
        attenuated_share=share(holes.attenuation < 0, np.ones(n, bool)),
    )
