"""Turn a run record (``model.Record``: an MCAP file read back, or a record kept in memory)
into a Rerun ``.rrd``; read positions back out of one."""

from __future__ import annotations

import contextlib
import itertools
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from ..io import move_into_place
from . import rerun_log as rl
from .model import Record

_ROW_ID = "rerun.controls.RowId"
_POSITIONS = "Points2D:positions"


def convert_record(
    record: Record,
    out_path: str | Path,
    color_by: str = "speed",
    speed_scale: float | None = None,
) -> Path:
    """Write ``record`` as an .rrd at ``out_path`` (complete or absent, never half-written)
    with the same entities, timelines and blueprint as the live recorder; returns the path."""
    out = Path(out_path)
    info = record.info
    style = rl.FrameStyle.of(info, color_by, speed_scale)
    stats = iter(record.statistics())
    first = next(stats, None)
    names = list(first.values) if first is not None else []
    frames = iter(record.frames())
    first_frame = next(frames, None)
    step, t = (first_frame.step, first_frame.t) if first_frame is not None else (0, 0.0)
    fd, tmp_name = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp_name)
    opened = None
    try:
        opened = rl.open_rrd(
            tmp,
            info.run_id,
            rl.make_blueprint(names, info),
            name=str(info.scene.get("scene", {}).get("name", info.run_id)),
        )
        rec = opened[0]
        rl.log_series_names(rec, names)
        rl.log_run_info(rec, info, step, t, lines=False)  # the line walls: their history
        dt = float(info.scene.get("scene", {}).get("dt", 0.0))
        logged = False
        for wall_step, segments in record.wall_segments():
            if logged or len(segments):  # as live: no line walls, nothing logged
                rl.set_time(rec, wall_step, wall_step * dt)
                rl.log_line_walls(rec, segments)
                logged = True
        if first_frame is not None:
            for frame in itertools.chain([first_frame], frames):
                rl.log_frame(rec, frame, style)
        if first is not None:
            for row in itertools.chain([first], stats):
                rl.log_statistics(rec, row)
        for event in record.events():
            rl.log_event(rec, event)
        for topic in record.measurement_topics():
            for doc in record.measurements(topic):
                values = {k: v for k, v in doc.items() if k not in ("step", "t")}
                rl.log_measurement(rec, int(doc["step"]), float(doc["t"]), topic, values)
        closing, opened = opened, None
        rl.close_rrd(*closing)
        move_into_place(tmp, out)
    except BaseException as exc:
        if opened is not None:
            with contextlib.suppress(OSError):
                rl.close_rrd(*opened)
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.filename == str(tmp):  # name the file asked for
            raise OSError(exc.errno, exc.strerror, str(out)) from None
        raise
    return out


def _points_from_chunks(path: Path, entity: str) -> dict[int, np.ndarray]:
    """Step -> positions of ``entity``, through the chunk API (``rerun.chunk.RrdReader``)."""
    import rerun as rr

    target = "/" + entity.strip("/")
    rows: list[tuple[bytes, int, np.ndarray]] = []
    for chunk in rr.chunk.RrdReader(path).stream():
        if chunk.entity_path != target or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if _POSITIONS not in batch.schema.names or rl.STEP not in batch.schema.names:
            continue
        row_ids = batch.column(_ROW_ID).to_pylist()
        steps = batch.column(rl.STEP).to_numpy(zero_copy_only=False)
        for row_id, step, part in zip(
            row_ids, steps, _split_rows(batch.column(_POSITIONS)), strict=True
        ):
            if part is not None and row_id is not None:  # (a row id is never null)
                rows.append((row_id, int(step), part))
    rows.sort(key=lambda row: row[0])  # row ids grow in logging order
    return {step: part for _, step, part in rows}


def _split_rows(lists: pa.Array[Any]) -> list[np.ndarray | None]:
    """An Arrow list<fixed_size_list<float, 2>> column as one complex array per row (None
    where the row holds no positions)."""
    if len(lists) == 0:
        return []
    valid = ~np.asarray(pc.is_null(lists).to_numpy(zero_copy_only=False), bool)
    lengths = np.asarray(pc.list_value_length(lists).fill_null(0).to_numpy(), np.int64)
    flat = pc.list_flatten(lists)  # honours slicing offsets, unlike .values
    xy = np.asarray(pc.list_flatten(flat).to_numpy(zero_copy_only=False), np.float64)
    xy = xy.reshape(-1, 2)
    parts = np.split(xy[:, 0] + 1j * xy[:, 1], np.cumsum(lengths)[:-1])
    return [part if ok else None for ok, part in zip(valid, parts, strict=True)]


def read_rrd_points(path: str | Path, entity: str = rl.PARTICLES) -> dict[int, np.ndarray]:
    """Step -> particle positions (complex x + iy, float32 precision) in an .rrd file, for
    each step at which ``entity`` holds points (the last logged, should a step repeat)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(path)
    return _points_from_chunks(path, entity)
