"""The density waves of a run for ``granflow analyze``: the holes of the axis density over
the steady window, the material's speed at each height from the recorded frames, the
kinematic-wave speed of the flux-density relation, and the correlation lag between boxes.

Only the bulk counts: the lowest boxes whose median density over the window is at least
``BULK`` of the densest box's; higher up the fill's surface has passed for most of the
window, and particles fall freely through sparse boxes."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import numpy as np

from ..record.model import Frame
from .density import AxisColumn
from .holes import detect_holes, pattern_contrast, summarise
from .kinematic import axis_flow
from .waves import wave_speed

LAG_ROWS = 9  # the correlation lag is taken over the lowest boxes, where the flow is steady
BULK = 0.5


def bulk_rows(axis: np.ndarray) -> int:
    """How many of the lowest boxes of ``axis`` (windows x boxes) hold the bulk: all up to
    the first whose median over the windows falls below ``BULK`` of the largest median."""
    medians = np.median(axis, axis=0)
    low = medians < BULK * medians.max()
    return int(np.argmax(low)) if low.any() else axis.shape[1]


def _median(values: np.ndarray) -> float | None:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if len(finite) else None


def axis_waves(
    t: np.ndarray,
    axis: np.ndarray,
    frames: list[Frame],
    column: AxisColumn,
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(analysis.json keys, arrays) of the steady axis density ``axis`` (windows x boxes)
    at times ``t`` and the recorded ``frames`` of the same window."""
    out: dict[str, Any] = {}
    heights = column.heights(axis.shape[1])
    lag_rows = min(LAG_ROWS, axis.shape[1])
    v, lag = wave_speed(t, heights[:lag_rows], axis[:, :lag_rows])
    out["wave_speed"] = v  # d0/s, > 0: density fluctuations travel upwards (lab frame)
    out["wave_lag_per_box_s"] = lag
    density = axis.mean(axis=0)
    bulk = bulk_rows(axis)
    flow = axis_flow(frames, column.grid())
    out.update(
        axis_speed_source=f"recorded frames ({flow.frames} in the steady window)",
        holes_bulk_top=float(heights[bulk - 1] + column.box / 2) if bulk else None,
        material_speed_median=_median(flow.speed[:bulk]),
        kinematic_speed_median=_median(flow.kinematic[:bulk]),  # lab frame
        kinematic_relative_median=_median(flow.kinematic[:bulk] - flow.speed[:bulk]),
    )
    arrays = {
        "axis_density_mean": density,
        "axis_speed": flow.speed,
        "axis_speed_sem": flow.speed_sem,
        "kinematic_speed": flow.kinematic,
        "kinematic_speed_sem": flow.kinematic_sem,
    }
    out["pattern_contrast"] = pattern_contrast(t, axis[:, :bulk])
    holes = detect_holes(t, heights[:bulk], axis[:, :bulk], flow.speed[:bulk])
    summary = asdict(summarise(holes))
    units = {"lifetime_median": "lifetime_median_s", "attenuation_median": "attenuation_per_d0"}
    out.update({f"holes_{units.get(k, k)}": val for k, val in summary.items()})
    arrays.update(
        holes_lab_speed=holes.lab_speed,
        holes_relative_speed=holes.relative_speed,
        holes_lifetime=holes.lifetime,
        holes_attenuation=holes.attenuation,
        holes_rows=holes.rows,
        holes_time=holes.time,
        holes_height=holes.height,
        holes_bottom=holes.bottom,
        holes_top=holes.top,
    )
    return out, arrays
