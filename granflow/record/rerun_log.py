"""Log granflow's records (``RunInfo``, ``Frame``, ``Statistics``, events) to a Rerun
recording, for viewing.

Entity paths (all under one recording):

- ``world``: a static ``Transform3D`` that flips y, so that up is up in Rerun's y-down
  2D view; everything spatial lies below it, in the simulation's own coordinates.
- ``world/particles``: ``Points2D`` (positions, radii = diameter / 2, colours) plus the
  particle ids as ``AnyValues`` (``particle_id``), one row per frame.
- ``world/walls/discs``: static ``Points2D`` of the fixed wall discs.
- ``world/walls/lines``: ``LineStrips2D``, one two-point strip per line wall, logged
  whenever the set of line walls changes (gates come and go).
- ``world/legend/bar``: a static colour bar to the right of the walls; ``world/legend/labels``:
  ``Points2D`` whose labels give the values at its ends, one row per frame.
- ``stats/NAME``: ``Scalars``, one entity per statistic.
- ``measurements/TOPIC/NAME``: ``Scalars`` of what observers publish (live runs only).
- ``events``: ``TextLog``, one line per event.
- ``run``: a static ``TextDocument`` with the run id, version, units and scene.

Timelines: ``step`` (a sequence) and ``time`` (a duration in simulated seconds). The
default blueprint puts the 2D view of ``world`` on the left, fitted to the walls and the colour
bar, and, on the right, one time-series plot per statistic over the whole run above the event
log; the time panel starts collapsed.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial import cKDTree

from .model import Frame, RunInfo, Statistics

APPLICATION_ID = "granflow"
STEP = "step"
TIME = "time"
WORLD = "world"
PARTICLES = "world/particles"
WALL_DISCS = "world/walls/discs"
WALL_LINES = "world/walls/lines"
LEGEND_BAR = "world/legend/bar"
LEGEND_LABELS = "world/legend/labels"
STATS = "stats"
MEASUREMENTS = "measurements"
EVENTS = "events"
RUN = "run"
COLOR_MODES = ("speed", "density")
FLUSH_TIMEOUT_S = 3.0

# Neighbours counted for the density colouring: centres closer than this many mean
# diameters of the pair. In a hexagonal packing that is the first shell only (6).
NEIGHBOUR_RANGE = 1.5
DENSITY_FULL = 6.0
# The speed colour scale runs between these percentiles of the frame's speeds.
SPEED_PERCENTILES = (5.0, 95.0)

WALL_COLOR = np.array([150, 150, 150], np.uint8)
LINE_COLOR = np.array([90, 90, 90], np.uint8)
_EVENT_LEVELS = {"run_started": "INFO", "run_ended": "INFO", "inserted": "DEBUG"}
_EVENT_IDS_SHOWN = 8
# The colour bar: its steps, its width and its gap from the walls, in the scene's lengths.
_BAR_STEPS = 32
_BAR_WIDTH = 2.0
_BAR_GAP = 3.0
_LABEL_ROOM = 0.12  # of the walls' width, right of the bar
_LABEL_OFFSET = 0.08  # of the bar's length, above and below it
_MARGIN = 0.03  # of the walls' larger extent, around the view
# One fixed colour per plot line, cycled (Tableau 10).
SERIES_RGB = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ],
    np.uint8,
)

# Viridis, sampled at five points: dark (slow, loose) to bright (fast, dense).
_CMAP_AT = np.linspace(0.0, 1.0, 5)
_CMAP_RGB = np.array(
    [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], float
)


# -- version shims ------------------------------------------------------------------------
def _scalars(value: float) -> Any:
    """``Scalars`` (rerun-sdk >= 0.23) or ``Scalar`` (older)."""
    cls = getattr(rr, "Scalars", None) or rr.Scalar
    return cls(value)


def _path_part(name: str) -> str:
    escape = getattr(rr, "escape_entity_path_part", None)
    return escape(name) if escape is not None else name.replace("/", "_").replace(" ", "_")


def set_time(rec: rr.RecordingStream, step: int, t: float) -> None:
    """Point both timelines of ``rec`` at ``step`` and ``t`` (simulated seconds)."""
    if hasattr(rec, "set_time"):
        rec.set_time(STEP, sequence=int(step))
        rec.set_time(TIME, duration=float(t))
    else:  # rerun-sdk < 0.23
        rec.set_time_sequence(STEP, int(step))
        rec.set_time_seconds(TIME, float(t))


# -- colours --------------------------------------------------------------------------------
def colormap(values: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 colours for ``values`` in [0, 1] (clipped), viridis-like."""
    v = np.clip(np.nan_to_num(np.asarray(values, float)), 0.0, 1.0)
    rgb = np.stack([np.interp(v, _CMAP_AT, _CMAP_RGB[:, c]) for c in range(3)], axis=-1)
    return np.rint(rgb).astype(np.uint8)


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


def color_range(
    frame: Frame, color_by: str = "speed", speed_scale: float | None = None
) -> tuple[float, float]:
    """The values at the dark and the bright end of the colour scale for ``frame``: for
    speed the 5th and 95th percentiles of its speeds (or 0 and ``speed_scale`` when given),
    for density 0 and 6 neighbours."""
    if color_by == "density":
        return 0.0, DENSITY_FULL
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
    frame: Frame, color_by: str = "speed", speed_scale: float | None = None
) -> np.ndarray:
    """(N, 3) uint8 colours: by speed or by neighbour count, on ``color_range``."""
    low, high = color_range(frame, color_by, speed_scale)
    if color_by == "speed":
        values = np.abs(np.asarray(frame.vel))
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
    unit = "m/s" if units == "si" else "d0/s"
    if fixed:
        return [f"|v| {high:.3g} {unit}", f"|v| {low:.3g} {unit}"]
    top, bottom = (f"p{p:g}" for p in reversed(SPEED_PERCENTILES))
    return [f"|v| {top}: {high:.3g} {unit}", f"|v| {bottom}: {low:.3g} {unit}"]


# -- the recording ------------------------------------------------------------------------
def _xy(z: np.ndarray) -> np.ndarray:
    z = np.asarray(z)
    return np.column_stack((z.real, z.imag)).astype(np.float32)


def wall_extent(info: RunInfo) -> tuple[complex, complex] | None:
    """The lower left and upper right corners around the walls (their discs' radii
    included), or None for a scene without walls."""
    if not (len(info.walls_pos) or len(info.segments)):
        return None
    z = np.concatenate((np.asarray(info.walls_pos), np.asarray(info.segments).ravel()))
    r = 0.5 * float(np.max(info.walls_diam, initial=0.0))
    return complex(z.real.min() - r, z.imag.min() - r), complex(z.real.max() + r, z.imag.max() + r)


def legend_ends(info: RunInfo) -> tuple[complex, complex] | None:
    """The bottom and the top of the colour bar: to the right of the walls, from a tenth
    to a half of their height; None without walls."""
    extent = wall_extent(info)
    if extent is None:
        return None
    low, high = extent
    x, h = high.real + _BAR_GAP + 0.5 * _BAR_WIDTH, high.imag - low.imag
    return complex(x, low.imag + 0.1 * h), complex(x, low.imag + 0.5 * h)


def view_bounds(info: RunInfo) -> rrb.VisualBounds2D | None:
    """The 2D view's visible range: the walls and the colour bar, with a margin."""
    extent, ends = wall_extent(info), legend_ends(info)
    if extent is None or ends is None:
        return None
    low, high = extent
    margin = _MARGIN * max(high.real - low.real, high.imag - low.imag)
    # Room for the labels, which are centred on the bar.
    right = ends[0].real + 0.5 * _BAR_WIDTH + _LABEL_ROOM * (high.real - low.real)
    # The view shows ``world`` with y flipped: its y range is minus the walls'.
    return rrb.VisualBounds2D(
        x_range=[low.real - margin, right + margin],
        y_range=[-high.imag - margin, -low.imag + margin],
    )


def _whole_run() -> dict[str, Any]:
    """Time-series settings that show the whole run: an independent, unbounded time axis."""
    infinite = rrb.TimeRangeBoundary.infinite()
    return {
        "axis_x": rrb.TimeAxis(
            link=rrb.components.LinkAxis.Independent,
            view_range=rrb.TimeRange(start=infinite, end=infinite),
        ),
        "time_ranges": rrb.VisibleTimeRange(STEP, start=infinite, end=infinite),
    }


def make_blueprint(stat_names: Iterable[str] = (), info: RunInfo | None = None) -> rrb.Blueprint:
    """The 2D view (left) beside one time-series plot per statistic and the event log."""
    bounds = view_bounds(info) if info is not None else None
    spatial = rrb.Spatial2DView(
        origin="/", contents=[f"/{WORLD}/**"], name="particles", visual_bounds=bounds
    )
    names = list(stat_names)
    plots: list[Any] = [
        rrb.TimeSeriesView(origin=f"/{STATS}/{_path_part(n)}", name=n, **_whole_run())
        for n in names
    ] or [rrb.TimeSeriesView(origin=f"/{STATS}", name="statistics", **_whole_run())]
    side = rrb.Vertical(
        rrb.Grid(*plots, grid_columns=2 if len(plots) > 2 else 1),
        rrb.TextLogView(origin=f"/{EVENTS}", name="events"),
        row_shares=[3, 1],
    )
    layout = rrb.Horizontal(spatial, side, column_shares=[1, 1])
    time_panel = rrb.TimePanel(state="collapsed", timeline=STEP)
    return rrb.Blueprint(layout, time_panel, collapse_panels=True)


def open_rrd(
    path: Path,
    run_id: str,
    blueprint: rrb.Blueprint | None = None,
    name: str | None = None,
    stream_to: str | None = None,
) -> rr.RecordingStream:
    """A new recording stream that writes to ``path`` (with ``blueprint`` as its default)
    and, given a viewer's gRPC URL ``stream_to``, streams the same data to that viewer."""
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=run_id)
    if stream_to is None:
        rec.save(str(path), default_blueprint=blueprint)
    else:
        rec.set_sinks(rr.FileSink(str(path)), rr.GrpcSink(stream_to), default_blueprint=blueprint)
    if name:
        rec.send_recording_name(name)
    return rec


def close_rrd(rec: rr.RecordingStream, timeout_s: float = FLUSH_TIMEOUT_S) -> None:
    """Flush ``rec`` and close its file (the .rrd is complete once this returns); a viewer
    that does not take the stream's rest within ``timeout_s`` seconds misses it."""
    try:
        rec.flush(timeout_sec=timeout_s)
    except Exception:  # a viewer that went away: the file sink has flushed all the same
        pass
    rec.disconnect()


def log_run_info(
    rec: rr.RecordingStream, info: RunInfo, step: int = 0, t: float = 0.0, lines: bool = True
) -> None:
    """The y flip, the wall discs (static), the line walls (at ``step``, unless ``lines`` is
    false), the colour bar (static) and the run text."""
    rec.log(WORLD, rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    if len(info.walls_pos):
        rec.log(
            WALL_DISCS,
            rr.Points2D(
                _xy(info.walls_pos), radii=0.5 * np.asarray(info.walls_diam), colors=WALL_COLOR
            ),
            static=True,
        )
    if lines and len(info.segments):
        set_time(rec, step, t)
        log_line_walls(rec, info.segments)
    ends = legend_ends(info)
    if ends is not None:
        low, high = ends
        edges = low + (high - low) * np.linspace(0.0, 1.0, _BAR_STEPS + 1)
        strips = np.stack((_xy(edges[:-1]), _xy(edges[1:])), axis=1)
        colors = colormap((np.arange(_BAR_STEPS) + 0.5) / _BAR_STEPS)
        rec.log(
            LEGEND_BAR, rr.LineStrips2D(strips, colors=colors, radii=0.5 * _BAR_WIDTH), static=True
        )
    text = json.dumps(
        {"run_id": info.run_id, "version": info.version, "units": info.units, "scene": info.scene},
        indent=2,
        default=str,
    )
    rec.log(RUN, rr.TextDocument(text, media_type="text/plain"), static=True)


def log_line_walls(rec: rr.RecordingStream, segments: np.ndarray) -> None:
    """The line walls present now ((S, 2) complex, a -> b), at the stream's current time."""
    seg = np.asarray(segments, np.complex128).reshape(-1, 2)
    strips = np.stack((_xy(seg[:, 0]), _xy(seg[:, 1])), axis=1)
    rec.log(WALL_LINES, rr.LineStrips2D(strips, colors=LINE_COLOR, radii=0.05))


@dataclass(frozen=True)
class FrameStyle:
    """How frames are drawn: the colouring, a fixed speed scale (None: percentiles of each
    frame), the units named in the colour bar's labels and the bar's ends (None: no bar)."""

    color_by: str = "speed"
    speed_scale: float | None = None
    units: str = "paper"
    legend: tuple[complex, complex] | None = None

    @classmethod
    def of(
        cls, info: RunInfo, color_by: str = "speed", speed_scale: float | None = None
    ) -> FrameStyle:
        """The style of a run's frames, with its colour bar beside its walls."""
        if color_by not in COLOR_MODES:
            raise ValueError(f"color_by must be one of {COLOR_MODES}, got {color_by!r}")
        return cls(color_by, speed_scale, info.units, legend_ends(info))


def log_frame(rec: rr.RecordingStream, frame: Frame, style: FrameStyle = FrameStyle()) -> None:
    """The particles of ``frame`` as ``Points2D`` at its step and time, and the values at
    the ends of the colour bar."""
    set_time(rec, frame.step, frame.t)
    ids = np.asarray(frame.ids, np.int64)
    rec.log(
        PARTICLES,
        rr.Points2D(
            _xy(frame.pos),
            radii=0.5 * np.asarray(frame.diam, np.float32),
            colors=particle_colors(frame, style.color_by, style.speed_scale),
        ),
        *([rr.AnyValues(particle_id=ids)] if len(ids) else []),
    )
    if style.legend is not None:
        low, high = color_range(frame, style.color_by, style.speed_scale)
        labels = legend_labels(
            low, high, style.color_by, style.units, fixed=style.speed_scale is not None
        )
        bottom, top = style.legend
        offset = _LABEL_OFFSET * (top - bottom)
        at = np.array([top + offset, bottom - offset])
        rec.log(LEGEND_LABELS, rr.Points2D(_xy(at), radii=0.0, labels=labels, show_labels=True))


def log_series_names(rec: rr.RecordingStream, names: Iterable[str], root: str = STATS) -> None:
    """Name and colour the plot lines (static ``SeriesLines``) of the statistics ``names``."""
    for k, name in enumerate(names):
        color = SERIES_RGB[k % len(SERIES_RGB)]
        rec.log(f"{root}/{_path_part(name)}", rr.SeriesLines(names=name, colors=color), static=True)


def log_statistics(rec: rr.RecordingStream, stats: Statistics) -> None:
    """Each statistic as a ``Scalars`` at ``stats/NAME``, at its step and time."""
    set_time(rec, stats.step, stats.t)
    for name, value in stats.values.items():
        rec.log(f"{STATS}/{_path_part(name)}", _scalars(float(value)))


def log_measurement(
    rec: rr.RecordingStream, step: int, t: float, topic: str, values: Mapping[str, Any]
) -> None:
    """The scalar numbers of a published measurement under ``measurements/TOPIC/NAME``
    (arrays and other values are left out)."""
    set_time(rec, step, t)
    for name, value in values.items():
        if isinstance(value, bool | int | float | np.number) or (
            isinstance(value, np.ndarray) and value.ndim == 0
        ):
            path = f"{MEASUREMENTS}/{_path_part(topic)}/{_path_part(name)}"
            rec.log(path, _scalars(float(value)))


def event_text(event: Mapping[str, Any]) -> str:
    """One line for an event dict (type, step, t, ids and any extra keys)."""
    ids = np.asarray(event.get("ids", ()), np.int64).ravel()
    text = f"{event['type']} at step {event['step']} (t = {float(event['t']):.6g})"
    if len(ids):
        shown = ", ".join(str(i) for i in ids[:_EVENT_IDS_SHOWN])
        more = f", ... ({len(ids)} in all)" if len(ids) > _EVENT_IDS_SHOWN else ""
        text += f": {len(ids)} particle{'s' if len(ids) != 1 else ''} [{shown}{more}]"
    extra = {k: v for k, v in event.items() if k not in ("id", "type", "step", "t", "ids")}
    if extra:
        text += " " + json.dumps(extra, default=str)
    return text


def log_event(rec: rr.RecordingStream, event: Mapping[str, Any]) -> None:
    """An event dict (type, step, t, ids, ...) as a ``TextLog`` line at ``events``."""
    set_time(rec, int(event["step"]), float(event["t"]))
    level = _EVENT_LEVELS.get(str(event["type"]), "INFO")
    rec.log(EVENTS, rr.TextLog(event_text(event), level=level))
