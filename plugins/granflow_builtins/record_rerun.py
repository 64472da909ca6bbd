"""The live Rerun recorder: writes the run to ``DIR/run.rrd`` while it runs, and streams it
to a viewer when given one."""

from __future__ import annotations

import contextlib
import weakref
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granflow import LiveRecorder, Simulation
from granflow.events import Event
from granflow.params import Param, declare, integer, one_of, optional, positive_real, text
from granflow.record import rerun_log as rl
from granflow.record.capture import frame_of, line_walls_of, run_info_of, statistics_of
from granflow.record.colors import COLOR_MODES
from granflow.record.model import Frame, Statistics
from granflow.record.rates import OUTFLOW_RATE, OutflowRate
from granflow.record.rrd_file import RrdFile
from granflow.triggers import Periodic


@dataclass
class Unsent:
    """What the recorder keeps until it sends a batch: frames with the events and the
    measurements (step, time, entity path, value) since the last frames were sent, and
    statistics samples."""

    frames: list[Frame] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    measured: list[tuple[int, float, str, float]] = field(default_factory=list)
    statistics: list[Statistics] = field(default_factory=list)

    def send_frames(self, rec: Any, style: rl.FrameStyle) -> None:
        rl.send_frames(rec, self.frames, style)
        rl.send_events(rec, self.events)
        rl.send_measurements(rec, self.measured)
        self.frames.clear()
        self.events.clear()
        self.measured.clear()

    def send_statistics(self, rec: Any) -> None:
        rl.send_statistics(rec, self.statistics)
        self.statistics.clear()


def _close_unfinished(rec: Any, rrd: RrdFile, unsent: Unsent, style: rl.FrameStyle) -> None:
    """Close the recording of a run that ended without its end (an exception): the file
    keeps what reached it and what was not sent yet; a write the disk refused was, or will
    be, reported by the run."""
    with contextlib.suppress(OSError):
        unsent.send_frames(rec, style)
        unsent.send_statistics(rec)
        rl.close_rrd(rec, rrd)


class RerunRecorder(LiveRecorder):
    """Logs a frame and the statistics every ``every`` steps and at the end, and every
    event, to ``file`` in the run's output folder (nothing is written without one).
    Frames are sent ``frames_batch`` at a time, as columns (1 sends each as it comes), with
    the events and the measurements published since the last were sent.

    Particles are coloured by ``color_by``: "speed" (from the 5th to the 95th percentile of
    the frame's speeds, or from 0 to ``speed_scale`` when given), "density" (how many
    particles have their centre within 1.5 mean pair diameters, over 6: the first shell of a
    hexagonal packing) or "spin" (the angular velocity, from minus to plus its 95th
    percentile in magnitude; zero everywhere in a run without rotation). The statistics are
    those of the MCAP record, ``outflow_rate`` included, sent ``stats_batch`` samples at a
    time (one call per statistic, not one per sample and statistic; 1 sends each as it
    comes). With ``stream_to`` (a viewer's gRPC URL, ``rerun+http://HOST:PORT/proxy``) the
    same data also goes to that viewer; one that is closed or never connects costs the run
    nothing. The file is readable while the run goes on and complete once the run has ended;
    a write the disk refuses ends the run with an OSError naming the file. Nothing runs on
    the steps between two of its trigger steps. A resumed run's recorder starts a new
    recording, carrying nothing from the checkpoint, at the resume step.
    """

    @declare(
        every=Param(integer(low=1), "steps between frames"),
        file=Param(text, "file name in the run's output folder"),
        color_by=Param(one_of(*COLOR_MODES), "what the disc colours show"),
        speed_scale=Param(
            optional(positive_real),
            "speed of full colour (default: the 95th percentile)",
            "length/s",
        ),
        stream_to=Param(optional(text), "a viewer's gRPC URL that the run streams to as well"),
        stats_batch=Param(integer(low=1), "statistics samples sent together"),
        frames_batch=Param(integer(low=1), "frames sent together"),
    )
    def __init__(
        self,
        every: int = 100,
        file: str = "run.rrd",
        color_by: str = "speed",
        speed_scale: float | None = None,
        stream_to: str | None = None,
        stats_batch: int = 10,
        frames_batch: int = 10,
    ) -> None:
        self.trigger = Periodic(every)
        self.stats_batch = stats_batch
        self.frames_batch = frames_batch
        self._unsent = Unsent()
        self.file = file
        self.color_by = color_by
        self.speed_scale = speed_scale
        self.stream_to = stream_to
        self._style = rl.FrameStyle()
        self._outflow = OutflowRate()
        self.rec: Any = None
        self._rrd: RrdFile | None = None
        self._finalizer: (
            weakref.finalize[[Any, RrdFile, Unsent, rl.FrameStyle], RerunRecorder] | None
        ) = None
        self._walls: np.ndarray | None = None
        self._last_step: int | None = None

    def stream(self, url: str) -> None:
        """Stream to the viewer at ``url`` (its gRPC URL) as well as writing the file."""
        self.stream_to = url

    def start(self, simulation: Simulation) -> None:
        if simulation.output_dir is None:
            return
        simulation.output_dir.mkdir(parents=True, exist_ok=True)
        info = run_info_of(simulation)
        self._style = rl.FrameStyle.of(info, self.color_by, self.speed_scale)
        names = [*statistics_of(simulation).values, OUTFLOW_RATE]
        self.rec, self._rrd = rl.open_rrd(
            simulation.output_dir / self.file,
            info.run_id,
            rl.make_blueprint(names, info),
            name=simulation.scene.name,
            stream_to=self.stream_to,
        )
        self._finalizer = weakref.finalize(
            self, _close_unfinished, self.rec, self._rrd, self._unsent, self._style
        )
        rl.log_series_names(self.rec, names)
        rl.log_run_info(self.rec, info, simulation.step, simulation.time)
        self._walls = info.segments
        self._check()

    def observe(self, simulation: Simulation) -> None:
        if self.rec is None:
            return
        self._sync_walls(simulation)
        self._last_step = simulation.step
        unsent = self._unsent
        unsent.frames.append(frame_of(simulation))
        if len(unsent.frames) >= self.frames_batch:
            unsent.send_frames(self.rec, self._style)
        unsent.statistics.append(self._outflow(statistics_of(simulation)))
        if len(unsent.statistics) >= self.stats_batch:
            unsent.send_statistics(self.rec)
        self._check()

    def _check(self) -> None:
        """End the run (an OSError naming the file) once the disk has refused a write."""
        if self._rrd is not None:
            self._rrd.check()

    def _sync_walls(self, simulation: Simulation) -> None:
        """Log the line walls again if they changed (a gate opened or closed)."""
        segments = line_walls_of(simulation)
        if self._walls is None or not np.array_equal(segments, self._walls):
            rl.set_time(self.rec, simulation.step, simulation.time)
            rl.log_line_walls(self.rec, segments)
            self._walls = segments

    def on_event(self, simulation: Simulation, event: Event) -> None:
        if self.rec is not None:
            self._sync_walls(simulation)
            self._unsent.events.append(event.to_dict())
            self._check()

    def on_publish(self, simulation: Simulation, topic: str, values: dict[str, Any]) -> None:
        if self.rec is not None:
            step, t = simulation.step, simulation.time
            scalars = rl.measurement_scalars(topic, values)
            self._unsent.measured += [(step, t, path, value) for path, value in scalars]

    def end(self, simulation: Simulation, summary: dict[str, Any]) -> None:
        if self.rec is None or self._rrd is None:
            return
        if self._last_step != simulation.step:  # the final state, off the trigger's grid
            self.observe(simulation)
        self._unsent.send_frames(self.rec, self._style)
        self._unsent.send_statistics(self.rec)
        if self._finalizer is not None:
            self._finalizer.detach()
        rec, rrd, self.rec, self._rrd = self.rec, self._rrd, None, None
        rl.close_rrd(rec, rrd)
