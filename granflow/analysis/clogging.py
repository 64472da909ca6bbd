"""Avalanches between clogs, as the 2D silo experiments measure them (To, Lai & Pak 2001;
Zuriguel et al. 2005; Janda et al. 2008): the sizes' survival function, an exponential fit
to its tail, the mean size with its error, the probability that a particle passing the
outlet clogs it, the jamming probability of a finite fill, and the arches' statistics."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..ensemble import Estimate

AVALANCHE = "avalanche"  # the event the clogs controller logs at each clog


def avalanche_log(events: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """The avalanches of a run's event log, the first left out: it began with the start-up
    fall of the fill, not behind an arch that a kick broke. Arrays of size, duration (s),
    start time (s), the arch's particle count and its span (NaN where no arch was found)."""
    logged = [e for e in events if e["type"] == AVALANCHE][1:]
    span = [math.nan if e.get("arch_span") is None else e["arch_span"] for e in logged]
    return {
        "avalanche_size": np.array([e["size"] for e in logged], np.int64),
        "avalanche_duration": np.array([e["duration"] for e in logged], float),
        "avalanche_t": np.array([e["t"] for e in logged], float),
        "arch_count": np.array([e["arch_count"] for e in logged], np.int64),
        "arch_span": np.array(span, float),
    }


def survival(sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(each distinct size s, the share of avalanches of size >= s): the survival function
    the experiments plot in semi-log.

    >>> s, share = survival(np.array([1, 2, 2, 5]))
    >>> s.tolist(), share.tolist()
    ([1, 2, 5], [1.0, 0.75, 0.25])
    """
    values, counts = np.unique(np.asarray(sizes), return_counts=True)
    above = np.cumsum(counts[::-1])[::-1]
    return values, above / max(len(sizes), 1)


@dataclass(frozen=True)
class TailFit:
    """An exponential tail, share(size >= s) ~ exp(-(s - start) / scale) for s >= start, by
    maximum likelihood on the ``n`` sizes from ``start`` on; ``scale_err`` = scale / sqrt(n)."""

    start: float
    scale: float
    scale_err: float
    n: int

    def to_dict(self) -> dict[str, Any]:
        return {"start": self.start, "scale": self.scale, "scale_err": self.scale_err, "n": self.n}


def exponential_tail(sizes: np.ndarray, start: float | None = None) -> TailFit | None:
    """The exponential fit to the sizes from ``start`` on (default: the median, so that the
    tail holds half of them), or None with fewer than five there. Sizes are counts, so the
    excess over ``start`` is geometric; its maximum-likelihood mean is the fitted scale."""
    sizes = np.asarray(sizes, float)
    if len(sizes) == 0:
        return None
    start = float(np.median(sizes)) if start is None else float(start)
    tail = sizes[sizes >= start]
    if len(tail) < 5:
        return None
    scale = float(np.mean(tail - start)) + 0.5  # the geometric mean, continuity-corrected
    return TailFit(start, scale, scale / math.sqrt(len(tail)), len(tail))


@dataclass(frozen=True)
class OutletClogging:
    """What one outlet's avalanches give: the mean size ``mean`` +- ``sem`` over ``count``
    avalanches, the probability ``p`` (+- ``p_err``) that a particle passing the outlet
    clogs it (1 / mean, the geometric law's parameter), and the arches' mean count and span."""

    outlet: float
    count: int
    mean: float | None
    sem: float | None
    p: float | None
    p_err: float | None
    arch_count: float | None
    arch_span: float | None
    tail: TailFit | None

    def jamming_probability(self, fill: int) -> float | None:
        """To et al.'s J: the chance that a hopper filled with ``fill`` particles jams
        before it empties, 1 - (1 - p)^fill, each passing particle clogging with p."""
        return None if self.p is None else 1.0 - (1.0 - self.p) ** fill

    def to_dict(self, fill: int | None = None) -> dict[str, Any]:
        out = {
            "outlet": self.outlet,
            "avalanches": self.count,
            "mean_avalanche": self.mean,
            "mean_avalanche_sem": self.sem,
            "p_clog": self.p,
            "p_clog_err": self.p_err,
            "arch_count_mean": self.arch_count,
            "arch_span_mean": self.arch_span,
            "tail": None if self.tail is None else self.tail.to_dict(),
        }
        if fill is not None:
            out["jamming_probability"] = self.jamming_probability(fill)
            out["jamming_fill"] = fill
        return out


def outlet_clogging(
    outlet: float, sizes: np.ndarray, arch_count: np.ndarray, arch_span: np.ndarray
) -> OutletClogging:
    """One outlet's measures from its pooled avalanches (every seed's, each run's first
    left out by ``avalanche_log``)."""
    sizes = np.asarray(sizes, float)
    size = Estimate.of(sizes.tolist())
    p = p_err = None
    if size.mean is not None and size.mean > 0:
        p = 1.0 / size.mean
        p_err = None if size.sem is None else size.sem / size.mean**2
    found = np.asarray(arch_count) > 0
    spans = np.asarray(arch_span, float)[found]
    return OutletClogging(
        outlet=float(outlet),
        count=len(sizes),
        mean=size.mean,
        sem=size.sem,
        p=p,
        p_err=p_err,
        arch_count=float(np.mean(np.asarray(arch_count)[found])) if found.any() else None,
        arch_span=float(np.mean(spans)) if len(spans) else None,
        tail=exponential_tail(sizes),
    )


def avalanche_results(
    events: list[dict[str, Any]], frames: list[Any]
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """A run's avalanche measures for its analysis: the count, mean size with its error and
    mean duration (scalars), the log itself, and the frame of the first logged clog with the
    ids of its arch (arrays; the frame nearest before the clog was seen, when one was kept)."""
    log = avalanche_log(events)
    sizes = log["avalanche_size"]
    size = Estimate.of(sizes.tolist())
    scalars: dict[str, Any] = {
        "avalanches": len(sizes),
        "mean_avalanche": size.mean,
        "mean_avalanche_sem": size.sem,
        "mean_avalanche_duration_s": (
            float(np.mean(log["avalanche_duration"])) if len(sizes) else None
        ),
    }
    arrays = dict(log)
    arched = [e for e in events if e["type"] == AVALANCHE][1:]
    arched = [e for e in arched if e["arch_count"] > 0]
    before = [f for f in frames if arched and f.t <= arched[0]["t"]]
    if before:
        frame = before[-1]
        arrays.update(
            arch_snap_pos=frame.pos,
            arch_snap_diam=frame.diam,
            arch_snap_ids=frame.ids,
            arch_ids=np.asarray(arched[0]["ids"], np.int64),
            arch_snap_t=np.array(frame.t),
        )
    return scalars, arrays
