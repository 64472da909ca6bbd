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
  ``Points2D`` at its ends (static) whose labels give the values there, one row per frame.
- ``stats/NAME``: ``Scalars``, one entity per statistic.
- ``measurements/TOPIC/NAME``: ``Scalars`` of the numbers observers publish.
- ``events``: ``TextLog``, one line per event.
- ``run``: a static ``TextDocument`` with the run id, version, units and scene.

Timelines: ``step`` (a sequence) and ``time`` (a duration in simulated seconds). The
default blueprint puts the 2D view of ``world`` on the left, fitted to the walls and the colour
bar, and, on the right, one time-series plot per statistic over the whole run above the event
log; the time panel starts collapsed.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from . import colors, layout
from .model import Frame, RunInfo, Statistics
from .rrd_file import RrdFile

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
FLUSH_TIMEOUT_S = 3.0

WALL_COLOR = np.array([150, 150, 150], np.uint8)
LINE_COLOR = np.array([90, 90, 90], np.uint8)
_EVENT_LEVELS = {"run_started": "INFO", "run_ended": "INFO", "inserted": "DEBUG"}
_EVENT_IDS_SHOWN = 8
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


_path_part = rr.escape_entity_path_part  # a name as one part of an entity path
_SCALARS = rr.Scalars.descriptor_scalars()  # the column of a statistic's values


def set_time(rec: rr.RecordingStream, step: int, t: float) -> None:
    """Point both timelines of ``rec`` at ``step`` and ``t`` (simulated seconds)."""
    rec.set_time(STEP, sequence=int(step))
    rec.set_time(TIME, duration=float(t))


# -- the recording ------------------------------------------------------------------------
def _xy(z: np.ndarray) -> np.ndarray:
    z = np.asarray(z)
    return np.column_stack((z.real, z.imag)).astype(np.float32)


def view_bounds(info: RunInfo) -> rrb.VisualBounds2D | None:
    """The 2D view's visible range (``layout.view_range``), None without walls."""
    corners = layout.view_range(info)
    if corners is None:
        return None
    low, high = corners
    # The view shows ``world`` with y flipped: its y range is minus the scene's.
    return rrb.VisualBounds2D(x_range=[low.real, high.real], y_range=[-high.imag, -low.imag])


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
) -> tuple[rr.RecordingStream, RrdFile]:
    """A new recording stream that writes to ``path`` (with ``blueprint`` as its default)
    and, given a viewer's gRPC URL ``stream_to``, streams the same data to that viewer;
    the file's ``check`` raises a write the system refused (``rrd_file``)."""
    rrd = RrdFile(path)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=run_id)
    try:
        if stream_to is None:
            rec.save(rrd.sink, default_blueprint=blueprint)
        else:
            sinks = (rr.FileSink(rrd.sink), rr.GrpcSink(stream_to))
            rec.set_sinks(*sinks, default_blueprint=blueprint)
        if name:
            rec.send_recording_name(name)
    except BaseException:
        with contextlib.suppress(OSError):  # the error that matters is the one raised here
            close_rrd(rec, rrd)
        raise
    return rec, rrd


def close_rrd(rec: rr.RecordingStream, rrd: RrdFile, timeout_s: float = FLUSH_TIMEOUT_S) -> None:
    """Flush ``rec`` and close its file (the .rrd is complete once this returns, or raises
    the OSError of a write the system refused); a viewer that does not take the stream's
    rest within ``timeout_s`` seconds misses it."""
    try:
        rec.flush(timeout_sec=timeout_s)
    except Exception:  # a viewer that went away: the file sink has flushed all the same
        pass
    rec.disconnect()
    rrd.close(timeout_s)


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
    ends = layout.legend_ends(info)
    if ends is not None:
        low, high = ends
        edges = low + (high - low) * np.linspace(0.0, 1.0, layout.BAR_STEPS + 1)
        strips = np.stack((_xy(edges[:-1]), _xy(edges[1:])), axis=1)
        steps = colors.colormap((np.arange(layout.BAR_STEPS) + 0.5) / layout.BAR_STEPS)
        rec.log(
            LEGEND_BAR,
            rr.LineStrips2D(strips, colors=steps, radii=0.5 * layout.BAR_WIDTH),
            static=True,
        )
        rec.log(
            LEGEND_LABELS,
            rr.Points2D(_xy(_label_anchors(ends)), radii=0.0, show_labels=True),
            static=True,
        )
    text = json.dumps(
        {"run_id": info.run_id, "version": info.version, "units": info.units, "scene": info.scene},
        indent=2,
        default=str,
    )
    rec.log(RUN, rr.TextDocument(text, media_type="text/plain"), static=True)


def _label_anchors(ends: tuple[complex, complex]) -> np.ndarray:
    """Where the colour bar's two labels stand: above its top and below its bottom."""
    bottom, top = ends
    offset = layout.LABEL_OFFSET * (top - bottom)
    return np.array([top + offset, bottom - offset])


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
        if color_by not in colors.COLOR_MODES:
            raise ValueError(f"color_by must be one of {colors.COLOR_MODES}, got {color_by!r}")
        return cls(color_by, speed_scale, info.units, layout.legend_ends(info))


_POSITIONS = rr.Points2D.descriptor_positions()
_RADII = rr.Points2D.descriptor_radii()
_COLORS = rr.Points2D.descriptor_colors()
_LABELS = rr.Points2D.descriptor_labels()


def points_batches(
    xy: np.ndarray, radii: np.ndarray, colours: np.ndarray
) -> list[rr.DescribedComponentBatch]:
    """The component batches of ``Points2D(xy, radii=radii, colors=colours)``, made
    directly (a third of the archetype's cost: a frame makes one every time)."""
    return [
        rr.components.Position2DBatch(xy).described(_POSITIONS),
        rr.components.RadiusBatch(radii).described(_RADII),
        rr.components.ColorBatch(colours).described(_COLORS),
    ]


def _frame_rows(
    frame: Frame, style: FrameStyle
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str] | None]:
    """What a frame logs: its positions, radii and colours, and the colour bar's labels
    (None without a bar)."""
    low, high = colors.color_range(frame, style.color_by, style.speed_scale)
    colours = colors.particle_colors(frame, style.color_by, style.speed_scale, scale=(low, high))
    labels = None
    if style.legend is not None:
        fixed = style.speed_scale is not None
        labels = colors.legend_labels(low, high, style.color_by, style.units, fixed=fixed)
    return _xy(frame.pos), 0.5 * np.asarray(frame.diam, np.float32), colours, labels


def log_frame(rec: rr.RecordingStream, frame: Frame, style: FrameStyle = FrameStyle()) -> None:
    """The particles of ``frame`` as ``Points2D`` at its step and time, and the values at
    the ends of the colour bar (the labels alone: ``log_run_info`` placed them)."""
    set_time(rec, frame.step, frame.t)
    xy, radii, colours, labels = _frame_rows(frame, style)
    batches = points_batches(xy, radii, colours)
    if len(frame.ids):
        batches += rr.AnyValues(particle_id=np.asarray(frame.ids, np.int64)).as_component_batches()
    rec.log(PARTICLES, batches)
    if labels is not None:
        rec.log(LEGEND_LABELS, [rr.components.TextBatch(labels).described(_LABELS)])


def _time_columns(steps: Sequence[int], times: Sequence[float]) -> list[rr.TimeColumn]:
    """The step and time timelines of rows sent as columns."""
    return [
        rr.TimeColumn(STEP, sequence=np.asarray(steps, np.int64)),
        rr.TimeColumn(TIME, duration=np.asarray(times, np.float64)),
    ]


def send_frames(
    rec: rr.RecordingStream, frames: Sequence[Frame], style: FrameStyle = FrameStyle()
) -> None:
    """Frames as columns at their steps and times: the rows ``log_frame`` logs one at a
    time, in a call for the particles, one for their ids (at the frames that have any) and
    one for the colour bar's labels."""
    if not frames:
        return
    rows = [_frame_rows(frame, style) for frame in frames]
    lengths = np.array([len(frame.ids) for frame in frames])
    indexes = _time_columns([f.step for f in frames], [f.t for f in frames])
    parts = [np.concatenate([row[k] for row in rows]) for k in range(3)]
    batches = points_batches(*parts)
    columns = [rr.ComponentColumn(b.component_descriptor(), b, lengths=lengths) for b in batches]
    rec.send_columns(PARTICLES, indexes=indexes, columns=columns)
    some = [k for k, n in enumerate(lengths) if n]
    if some:
        ids = np.concatenate([np.asarray(frames[k].ids, np.int64) for k in some])
        (batch,) = rr.AnyValues(particle_id=ids).as_component_batches()
        column = rr.ComponentColumn(batch.component_descriptor(), batch, lengths=lengths[some])
        at = _time_columns([frames[k].step for k in some], [frames[k].t for k in some])
        rec.send_columns(PARTICLES, indexes=at, columns=[column])
    if style.legend is not None:
        texts = rr.components.TextBatch([text for row in rows for text in row[3] or ()])
        column = rr.ComponentColumn(_LABELS, texts, lengths=[2] * len(rows))
        rec.send_columns(LEGEND_LABELS, indexes=indexes, columns=[column])


def log_series_names(rec: rr.RecordingStream, names: Iterable[str], root: str = STATS) -> None:
    """Name and colour the plot lines (static ``SeriesLines``) of the statistics ``names``."""
    for k, name in enumerate(names):
        color = SERIES_RGB[k % len(SERIES_RGB)]
        rec.log(
            f"{root}/{_path_part(name)}",
            rr.SeriesLines(names=name, colors=color),
            static=True,
        )


def log_statistics(rec: rr.RecordingStream, stats: Statistics) -> None:
    """Each statistic as a ``Scalars`` at ``stats/NAME``, at its step and time."""
    set_time(rec, stats.step, stats.t)
    for name, value in stats.values.items():
        rec.log(f"{STATS}/{_path_part(name)}", rr.Scalars(float(value)))


def send_statistics(rec: rr.RecordingStream, samples: Sequence[Statistics]) -> None:
    """Samples of the statistics, each statistic's as one column at the samples' steps and
    times: the rows ``log_statistics`` logs one at a time, in one call per statistic."""
    if not samples:
        return
    n = len(samples)
    indexes = _time_columns([s.step for s in samples], [s.t for s in samples])
    for name in samples[0].values:
        values = np.fromiter((s.values[name] for s in samples), np.float64, n)
        column = rr.ComponentColumn(_SCALARS, rr.components.ScalarBatch(values))  # one a row
        rec.send_columns(f"{STATS}/{_path_part(name)}", indexes=indexes, columns=[column])


def measurement_scalars(topic: str, values: Mapping[str, Any]) -> list[tuple[str, float]]:
    """The entity paths and values of a published measurement's scalar numbers, under
    ``measurements/TOPIC/NAME`` (arrays and other values are left out)."""
    return [
        (f"{MEASUREMENTS}/{_path_part(topic)}/{_path_part(name)}", float(value))
        for name, value in values.items()
        if isinstance(value, bool | int | float | np.number)
        or (isinstance(value, np.ndarray) and value.ndim == 0)
    ]


def log_measurement(
    rec: rr.RecordingStream, step: int, t: float, topic: str, values: Mapping[str, Any]
) -> None:
    """The scalar numbers of a published measurement as ``Scalars`` (``measurement_scalars``)."""
    set_time(rec, step, t)
    for path, value in measurement_scalars(topic, values):
        rec.log(path, rr.Scalars(value))


def send_measurements(
    rec: rr.RecordingStream, rows: Sequence[tuple[int, float, str, float]]
) -> None:
    """Rows (step, time, entity path, value) of ``measurement_scalars`` as one column per
    path: the rows ``log_measurement`` logs one at a time."""
    paths: dict[str, list[tuple[int, float, float]]] = {}
    for step, t, path, value in rows:
        paths.setdefault(path, []).append((step, t, value))
    for path, kept in paths.items():
        steps, times, values = zip(*kept, strict=True)
        batch = rr.components.ScalarBatch(np.asarray(values, np.float64))
        column = rr.ComponentColumn(_SCALARS, batch)  # one a row
        rec.send_columns(path, indexes=_time_columns(steps, times), columns=[column])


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


def event_level(event: Mapping[str, Any]) -> str:
    """The ``TextLog`` level of an event dict."""
    return _EVENT_LEVELS.get(str(event["type"]), "INFO")


def log_event(rec: rr.RecordingStream, event: Mapping[str, Any]) -> None:
    """An event dict (type, step, t, ids, ...) as a ``TextLog`` line at ``events``."""
    set_time(rec, int(event["step"]), float(event["t"]))
    rec.log(EVENTS, rr.TextLog(event_text(event), level=event_level(event)))


def send_events(rec: rr.RecordingStream, events: Sequence[Mapping[str, Any]]) -> None:
    """Event dicts as ``TextLog`` columns at their steps and times: the rows ``log_event``
    logs one at a time, in one call."""
    if not events:
        return
    indexes = _time_columns([int(e["step"]) for e in events], [float(e["t"]) for e in events])
    columns = rr.TextLog.columns(
        text=[event_text(e) for e in events], level=[event_level(e) for e in events]
    )
    rec.send_columns(EVENTS, indexes=indexes, columns=columns)
