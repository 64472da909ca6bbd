"""The Rerun output: the live recorder, the record converter and reading an .rrd back."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr
import rerun.blueprint as rrb
from granflow_builtins.record_rerun import RerunRecorder

import granflow
from granflow.errors import SceneError
from granflow.record import colors, layout
from granflow.record import rerun_log as rl
from granflow.record.capture import frame_of
from granflow.record.memory import MemoryRecord
from granflow.record.model import Frame, RunInfo, Statistics
from granflow.record.rerun_convert import convert_record, read_rrd_points

STEPS = 300
EVERY = 50


@pytest.fixture(autouse=True, scope="module")
def strict_rerun() -> Iterator[None]:
    """Make Rerun raise on a logging mistake instead of warning."""
    before = rr.strict_mode()
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(before)


def _run(scene: granflow.Scene, out: Path | None, **recorder: Any) -> tuple[MemoryRecord, Any]:
    keep = MemoryRecord(recorder.get("every", EVERY), run_id="stand-in")
    rec = RerunRecorder(**{"every": EVERY, **recorder})
    sim = granflow.Simulation(scene, observers=[rec, keep], output_dir=out)
    sim.run(STEPS)
    sim.finish()
    return keep, rec


def _chunks(path: Path, entity: str | None, blueprint: bool = False) -> list[Any]:
    """The chunks of one entity (all when None) of the recording or of its blueprint."""
    reader = rr.chunk.RrdReader(path)
    store = reader.blueprints()[0] if blueprint else None
    return [c for c in reader.stream(store=store) if entity in (None, c.entity_path)]


def _column(path: Path, entity: str, column: str) -> dict[int, Any]:
    """Step -> the value of one component column (rows that have it)."""
    out: dict[int, Any] = {}
    for chunk in _chunks(path, entity):
        batch = chunk.to_record_batch()
        if column not in batch.schema.names:
            continue
        for step, value in zip(
            batch.column(rl.STEP).to_pylist(), batch.column(column).to_pylist(), strict=True
        ):
            if value is not None:
                out[step] = value
    return out


def _assert_same_points(points: dict[int, np.ndarray], frames: list[Frame]) -> None:
    assert sorted(points) == [f.step for f in frames]
    for frame in frames:
        got = points[frame.step]
        assert got.shape == frame.pos.shape
        # Rerun stores positions as float32: equal to the float64 values rounded once.
        np.testing.assert_array_equal(got.real, frame.pos.real.astype(np.float32))
        np.testing.assert_array_equal(got.imag, frame.pos.imag.astype(np.float32))


@pytest.fixture(scope="module")
def live_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, MemoryRecord]:
    out = tmp_path_factory.mktemp("live")
    keep, _ = _run(granflow.load_scene("small_hopper"), out)
    return out / "run.rrd", keep


def test_live_recorder_holds_the_frames_and_positions(live_run: tuple[Path, MemoryRecord]) -> None:
    path, keep = live_run
    frames = list(keep.frames())
    assert [f.step for f in frames] == list(range(0, STEPS + 1, EVERY))
    _assert_same_points(read_rrd_points(path), frames)


def test_live_recorder_logs_ids_statistics_events_walls_and_time(
    live_run: tuple[Path, MemoryRecord],
) -> None:
    path, keep = live_run
    frames = list(keep.frames())
    ids = _column(path, "/" + rl.PARTICLES, "particle_id")
    for frame in frames:
        np.testing.assert_array_equal(ids[frame.step], frame.ids)
    radii = _column(path, "/" + rl.PARTICLES, "Points2D:radii")
    np.testing.assert_allclose(radii[0], 0.5 * frames[0].diam, rtol=1e-6)
    stats = list(keep.statistics())
    for name in stats[0].values:
        series = _column(path, f"/{rl.STATS}/{name}", "Scalars:scalars")
        assert sorted(series) == [s.step for s in stats]
        np.testing.assert_allclose(
            [series[s.step][0] for s in stats], [s.values[name] for s in stats]
        )
    texts = _column(path, "/" + rl.EVENTS, "TextLog:text")
    assert texts[0][0].startswith("run_started at step 0")
    assert texts[STEPS][0].startswith(f"run_ended at step {STEPS}")
    walls = [c for c in _chunks(path, "/" + rl.WALL_DISCS) if c.is_static]
    batch = walls[0].to_record_batch()
    assert len(batch.column("Points2D:positions").to_pylist()[0]) == len(keep.info.walls_pos)
    flip = [c for c in _chunks(path, "/" + rl.WORLD) if c.is_static][0].to_record_batch()
    assert flip.column("Transform3D:scale").to_pylist()[0] == [[1.0, -1.0, 1.0]]
    # The time timeline is a duration in simulated seconds.
    chunk = _chunks(path, "/" + rl.PARTICLES)[0].to_record_batch()
    dt = granflow.load_scene("small_hopper").dt
    steps = np.asarray(chunk.column(rl.STEP).to_pylist())
    seconds = chunk.column(rl.TIME).cast("int64").to_numpy() * 1e-9
    np.testing.assert_allclose(seconds, steps * dt, atol=1e-9)


def _view_kinds(path: Path) -> list[str]:
    """The class identifiers of the views in the file's blueprint."""
    kinds: list[str] = []
    for chunk in _chunks(path, None, blueprint=True):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            column = batch.column("ViewBlueprint:class_identifier").to_pylist()
            kinds += [kind for row in column for kind in row]
    return kinds


def test_blueprint_is_present(live_run: tuple[Path, MemoryRecord]) -> None:
    path, keep = live_run
    assert len(rr.chunk.RrdReader(path).blueprints()) == 1
    kinds = _view_kinds(path)
    assert kinds.count("2D") == 1 and kinds.count("TextLog") == 1
    # The record's statistics and the outflow rate derived from them.
    assert kinds.count("TimeSeries") == len(next(keep.statistics()).values) + 1


def test_converter_matches_the_record(live_run: tuple[Path, MemoryRecord], tmp_path: Path) -> None:
    _, keep = live_run
    out = convert_record(keep, tmp_path / "converted.rrd")
    assert out == tmp_path / "converted.rrd" and out.is_file()
    assert [p.name for p in tmp_path.iterdir()] == ["converted.rrd"]  # no temporary left
    _assert_same_points(read_rrd_points(out), list(keep.frames()))
    assert rr.chunk.RrdReader(out).recordings()[0].recording_id == "stand-in"
    kinds = _view_kinds(out)
    assert kinds.count("2D") == 1 and kinds.count("TimeSeries") == 5
    texts = _column(out, "/" + rl.EVENTS, "TextLog:text")
    assert len(texts) == len({e["step"] for e in keep.events()})


def test_converter_on_a_synthetic_record(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    pos = [rng.normal(size=5) + 1j * rng.normal(size=5) for _ in range(3)]
    pos.append(np.empty(0, complex))  # every particle gone

    class StandIn:
        info = RunInfo(
            run_id="synthetic",
            version="0",
            units="paper",
            scene={"scene": {"name": "synthetic"}},
            walls_pos=np.array([0j, 1 + 0j]),
            walls_diam=np.array([0.5, 0.5]),
            segments=np.array([[-3 - 1j, 3 - 1j]]),
        )

        def frames(self) -> Iterator[Frame]:
            for k, p in enumerate(pos):
                n = len(p)
                yield Frame(10 * k, 0.01 * k, np.arange(n), p, 0 * p, np.ones(n))

        def events(self) -> Iterator[dict[str, Any]]:
            yield {"type": "discharged", "step": 10, "t": 0.01, "ids": [3, 4], "reason": "outlet"}

        def statistics(self) -> Iterator[Statistics]:
            for k in range(3):
                yield Statistics(10 * k, 0.01 * k, {"particles": 5.0, "kinetic_energy": k})

        def measurement_topics(self) -> list[str]:
            return []

        def measurements(self, topic: str) -> list[dict[str, Any]]:
            return []

        def wall_segments(self) -> Iterator[tuple[int, np.ndarray]]:
            yield 0, self.info.segments

    out = convert_record(StandIn(), tmp_path / "s.rrd", color_by="density")
    points = read_rrd_points(out)
    assert sorted(points) == [0, 10, 20, 30]
    for k, p in enumerate(pos):
        np.testing.assert_allclose(points[10 * k], p, rtol=1e-6, atol=1e-6)
    texts = _column(out, "/" + rl.EVENTS, "TextLog:text")
    assert "discharged" in texts[10][0] and "2 particles [3, 4]" in texts[10][0]
    lines = _column(out, "/" + rl.WALL_LINES, "LineStrips2D:strips")
    assert lines[0] == [[[-3.0, -1.0], [3.0, -1.0]]]
    assert _column(out, f"/{rl.STATS}/kinetic_energy", "Scalars:scalars") == {
        0: [0.0],
        10: [1.0],
        20: [2.0],
    }


def test_color_by_density(tmp_path: Path) -> None:
    keep, _ = _run(granflow.load_scene("small_hopper"), tmp_path, color_by="density", every=150)
    logged = _column(tmp_path / "run.rrd", "/" + rl.PARTICLES, "Points2D:colors")
    frames = list(keep.frames())
    assert sorted(logged) == [f.step for f in frames]
    for frame in frames:
        want = colors.particle_colors(frame, "density")
        packed = (want[:, 0].astype(np.uint32) << 24) | (want[:, 1].astype(np.uint32) << 16)
        packed |= (want[:, 2].astype(np.uint32) << 8) | 0xFF
        np.testing.assert_array_equal(np.asarray(logged[frame.step], np.uint32), packed)
    # At the start every particle is at rest (one speed colour) but not equally crowded.
    start = np.asarray(logged[0])
    assert len(np.unique(start)) > 1
    assert len(np.unique(colors.particle_colors(frames[0], "speed"), axis=0)) == 1


def test_neighbour_counts_on_a_hexagonal_patch() -> None:
    centre = [0j]
    ring = list(np.exp(1j * np.pi / 3 * np.arange(6)))
    far = [10 + 0j]
    pos = np.array(centre + ring + far)
    counts = colors.neighbour_counts(pos, np.ones(len(pos)))
    # Centre: 6; each ring disc: the centre and two ring neighbours; the far one: none.
    np.testing.assert_array_equal(counts, [6, 3, 3, 3, 3, 3, 3, 0])
    assert colors.neighbour_counts(np.array([0j]), np.ones(1)).tolist() == [0]


def test_gate_walls_come_and_go(tmp_path: Path) -> None:
    scene = granflow.load_scene("small_hopper", ["sources.outlet.opens_at=0.02"])  # step 100
    _run(scene, tmp_path, every=EVERY)
    lines = _column(tmp_path / "run.rrd", "/" + rl.WALL_LINES, "LineStrips2D:strips")
    assert sorted(lines) == [0, 100]
    assert len(lines[0]) == 1 and lines[100] == []


def test_no_output_dir_writes_nothing(tmp_path: Path) -> None:
    _, recorder = _run(granflow.load_scene("small_hopper"), None)
    assert recorder.rec is None


def test_bad_parameters() -> None:
    with pytest.raises(SceneError):
        RerunRecorder(color_by="pressure")
    with pytest.raises(SceneError):
        RerunRecorder(every=0)
    with pytest.raises(ValueError):
        colors.particle_colors(
            Frame(0, 0.0, np.arange(1), np.zeros(1, complex), np.zeros(1, complex), np.ones(1)),
            "pressure",
        )


def test_read_rrd_points_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        read_rrd_points(tmp_path / "absent.rrd")


@pytest.mark.skipif(not hasattr(granflow.Simulation, "publish"), reason="no publish")
def test_published_measurements_become_series(tmp_path: Path) -> None:
    class Publisher(granflow.Observer):
        trigger = granflow.Periodic(100)

        def observe(self, simulation: granflow.Simulation) -> None:
            simulation.publish("probe", {"phi": 0.5 * simulation.step, "profile": np.ones(3)})

    sim = granflow.Simulation(
        granflow.load_scene("small_hopper"),
        observers=[RerunRecorder(every=100), Publisher()],
        output_dir=tmp_path,
    )
    sim.run(200)
    sim.finish()
    series = _column(tmp_path / "run.rrd", f"/{rl.MEASUREMENTS}/probe/phi", "Scalars:scalars")
    assert series == {0: [0.0], 100: [50.0], 200: [100.0]}
    assert not _chunks(tmp_path / "run.rrd", f"/{rl.MEASUREMENTS}/probe/profile")


def test_final_frame_off_the_grid(tmp_path: Path) -> None:
    sim = granflow.Simulation(
        granflow.load_scene("small_hopper"),
        observers=[RerunRecorder(every=100)],
        output_dir=tmp_path,
    )
    sim.run(130)
    sim.finish()
    final = frame_of(sim)
    points = read_rrd_points(tmp_path / "run.rrd")
    assert sorted(points) == [0, 100, 130]
    np.testing.assert_array_equal(points[130].imag, final.pos.imag.astype(np.float32))


def _blueprint_column(path: Path, column: str) -> list[Any]:
    """Every value of one column of the file's blueprint."""
    values: list[Any] = []
    for chunk in _chunks(path, None, blueprint=True):
        batch = chunk.to_record_batch()
        if column in batch.schema.names:
            values += [v for row in batch.column(column).to_pylist() for v in row]
    return values


def test_blueprint_shows_the_whole_run_with_the_time_panel_collapsed(
    live_run: tuple[Path, MemoryRecord],
) -> None:
    path, keep = live_run
    plots = len(next(keep.statistics()).values) + 1
    links = _blueprint_column(path, "TimeAxis:link")
    assert links == [rrb.components.LinkAxis.Independent.value] * plots
    unbounded = {"start": None, "end": None}  # infinite on both sides
    assert _blueprint_column(path, "TimeAxis:view_range") == [unbounded] * plots
    ranges = _blueprint_column(path, "VisibleTimeRanges:ranges")
    assert ranges == [{"timeline": rl.STEP, "range": unbounded}] * plots
    collapsed = rrb.components.PanelState.Collapsed.value
    assert _blueprint_column(path, "TimePanelBlueprint:state") == [collapsed]


def test_speed_colours_span_the_frames_percentiles() -> None:
    speed = np.linspace(0.0, 10.0, 101)
    frame = Frame(0, 0.0, np.arange(101), np.zeros(101, complex), speed + 0j, np.ones(101))
    low, high = colors.color_range(frame)
    assert (low, high) == pytest.approx((0.5, 9.5))
    rgb = colors.particle_colors(frame)
    # Below the 5th percentile all dark, above the 95th all bright, a gradient between.
    assert (rgb[speed <= low] == rgb[0]).all() and (rgb[speed >= high] == rgb[-1]).all()
    assert len(np.unique(rgb[(speed > low) & (speed < high)], axis=0)) > 20
    assert colors.color_range(frame, speed_scale=4.0) == (0.0, 4.0)
    assert colors.legend_labels(low, high, "speed", "paper") == [
        "|v| p95: 9.5 d0/s",
        "|v| p5: 0.5 d0/s",
    ]
    assert colors.legend_labels(0.0, 6.0, "density", "si") == ["6 neighbours", "0 neighbours"]


def test_colour_bar_and_view_around_the_walls(live_run: tuple[Path, MemoryRecord]) -> None:
    path, keep = live_run
    assert keep.info is not None
    (w_low, w_high) = layout.wall_extent(keep.info)  # type: ignore[misc]
    bottom, top = layout.legend_ends(keep.info)  # type: ignore[misc]
    v_low, v_high = layout.view_range(keep.info)  # type: ignore[misc]
    assert w_high.real < bottom.real == top.real < v_high.real
    assert w_low.imag < bottom.imag < top.imag < w_high.imag
    assert v_low.real < w_low.real and v_low.imag < w_low.imag and v_high.imag > w_high.imag
    labels = _column(path, "/" + rl.LEGEND_LABELS, "Points2D:labels")
    assert sorted(labels) == list(range(0, STEPS + 1, EVERY))
    assert labels[STEPS][0].startswith("|v| p95:") and labels[STEPS][1].startswith("|v| p5:")


def _times(path: Path, entity: str, column: str = "Scalars:scalars") -> dict[int, Any]:
    """Step -> time of the rows of one entity's ``column``."""
    out: dict[int, Any] = {}
    for chunk in _chunks(path, entity):
        batch = chunk.to_record_batch()
        if column in batch.schema.names:
            steps, times = batch.column(rl.STEP).to_pylist(), batch.column(rl.TIME).to_pylist()
            out |= dict(zip(steps, times, strict=True))
    return out


@pytest.mark.parametrize("batch", [1, 4])
def test_statistics_sent_in_batches_are_the_rows_logged_one_by_one(
    tmp_path: Path, batch: int
) -> None:
    """The live recorder sends its statistics ``stats_batch`` samples at a time (7 samples
    over 300 steps: a batch left over at the end): the same rows at the same steps and
    times, with the same values, as the converter's row by row."""
    keep, _ = _run(granflow.load_scene("small_hopper"), tmp_path / "live", stats_batch=batch)
    live, converted = tmp_path / "live" / "run.rrd", tmp_path / "converted.rrd"
    convert_record(keep, converted)
    stats = list(keep.statistics())
    assert len(stats) == 7
    for name in stats[0].values:
        entity = f"/{rl.STATS}/{name}"
        values = _column(live, entity, "Scalars:scalars")
        assert sorted(values) == [s.step for s in stats]
        assert values == _column(converted, entity, "Scalars:scalars")
        assert _times(live, entity) == _times(converted, entity)


@pytest.mark.parametrize("n", [0, 5])
def test_points_batches_are_the_archetypes(n: int) -> None:
    """A frame's particles go as component batches made directly: the same descriptors and
    arrays as the ``Points2D`` archetype's."""
    rng = np.random.default_rng(n)
    xy = rng.normal(size=(n, 2)).astype(np.float32)
    radii = rng.random(n).astype(np.float32)
    colours = rng.integers(0, 256, (n, 3)).astype(np.uint8)
    want = rr.Points2D(xy, radii=radii, colors=colours).as_component_batches()
    got = rl.points_batches(xy, radii, colours)
    assert len(got) == len(want) == 3
    for g, w in zip(got, want, strict=True):
        assert g.component_descriptor() == w.component_descriptor()
        assert g.as_arrow_array().equals(w.as_arrow_array())


def test_colour_bar_labels_stand_at_static_anchors(live_run: tuple[Path, MemoryRecord]) -> None:
    """The labels' places are logged once, static, above and below the bar; each frame logs
    its two texts alone."""
    path, keep = live_run
    assert keep.info is not None
    chunks = _chunks(path, "/" + rl.LEGEND_LABELS)
    static = [c.to_record_batch() for c in chunks if c.is_static]
    assert len(static) == 1 and "Points2D:labels" not in static[0].schema.names
    bottom, top = layout.legend_ends(keep.info)  # type: ignore[misc]
    offset = layout.LABEL_OFFSET * (top - bottom)
    at = np.array([top + offset, bottom - offset])
    want = np.column_stack((at.real, at.imag)).astype(np.float32).tolist()
    assert static[0].column("Points2D:positions").to_pylist() == [want]
    assert static[0].column("Points2D:show_labels").to_pylist() == [[True]]
    for chunk in chunks:
        if not chunk.is_static:
            names = set(chunk.to_record_batch().schema.names)
            assert "Points2D:labels" in names and "Points2D:positions" not in names


def test_colormap_clips_and_takes_nan_as_zero() -> None:
    dark, middle, bright = colors._CMAP_RGB[[0, 2, 4]].astype(np.uint8)
    got = colors.colormap(np.array([np.nan, np.inf, -np.inf, -0.5, 0.0, 0.5, 1.0, 2.0]))
    assert got.dtype == np.uint8 and got.shape == (8, 3)
    want = [dark, bright, dark, dark, dark, middle, bright, bright]
    np.testing.assert_array_equal(got, np.array(want))
    assert colors.colormap(np.empty(0)).shape == (0, 3)


FRAME_COLUMNS = (
    ("/" + rl.PARTICLES, "Points2D:positions"),
    ("/" + rl.PARTICLES, "Points2D:radii"),
    ("/" + rl.PARTICLES, "Points2D:colors"),
    ("/" + rl.PARTICLES, "particle_id"),
    ("/" + rl.LEGEND_LABELS, "Points2D:labels"),
)


def _frame_rows(path: Path) -> dict[tuple[str, str], dict[int, Any]]:
    return {(entity, name): _column(path, entity, name) for entity, name in FRAME_COLUMNS}


def test_frames_sent_as_columns_are_the_rows_logged_one_by_one(tmp_path: Path) -> None:
    """send_frames gives the rows log_frame logs frame by frame, a frame with no particles
    included (no ids at it), at the same steps and times."""
    rng = np.random.default_rng(2)
    sizes = [5, 3, 0, 4]
    frames = [
        Frame(
            10 * k,
            0.01 * k,
            np.arange(n) + k,
            rng.normal(size=n) + 1j * rng.normal(size=n),
            rng.normal(size=n) + 1j * rng.normal(size=n),
            rng.uniform(0.8, 1.2, n),
        )
        for k, n in enumerate(sizes)
    ]
    info = RunInfo("s", "0", "paper", {}, np.array([0j, 4 + 4j]), np.ones(2), np.empty((0, 2)))
    style = rl.FrameStyle.of(info)
    assert style.legend is not None
    rows, times = {}, {}
    for way in ("logged", "sent"):
        rec, rrd = rl.open_rrd(tmp_path / f"{way}.rrd", "s")
        rl.log_run_info(rec, info)
        if way == "logged":
            for frame in frames:
                rl.log_frame(rec, frame, style)
        else:
            rl.send_frames(rec, frames[:1], style)
            rl.send_frames(rec, frames[1:], style)
        rl.close_rrd(rec, rrd)
        path = tmp_path / f"{way}.rrd"
        rows[way] = _frame_rows(path)
        times[way] = [_times(path, entity, name) for entity, name in FRAME_COLUMNS]
    assert rows["sent"] == rows["logged"] and times["sent"] == times["logged"]
    positions = rows["sent"][("/" + rl.PARTICLES, "Points2D:positions")]
    assert sorted(positions) == [0, 10, 20, 30] and positions[20] == []
    assert sorted(rows["sent"][("/" + rl.PARTICLES, "particle_id")]) == [0, 10, 30]


@pytest.mark.parametrize("batch", [1, 4])
def test_the_live_recorder_sends_frames_in_batches(tmp_path: Path, batch: int) -> None:
    """The live recorder's frames, sent ``frames_batch`` at a time (7 frames over 300 steps:
    a batch left over at the end), are the converter's, frame by frame."""
    keep, _ = _run(granflow.load_scene("small_hopper"), tmp_path / "live", frames_batch=batch)
    live, converted = tmp_path / "live" / "run.rrd", tmp_path / "converted.rrd"
    convert_record(keep, converted)
    assert len(list(keep.frames())) == 7
    assert _frame_rows(live) == _frame_rows(converted)
    steps = sorted(_frame_rows(live)[("/" + rl.PARTICLES, "Points2D:positions")])
    assert steps == [f.step for f in keep.frames()]


class Publisher(granflow.Observer):
    """Publishes a scalar and an array every 50 steps."""

    trigger = granflow.Periodic(50)

    def observe(self, simulation: granflow.Simulation) -> None:
        simulation.publish("probe", {"phi": 0.5 * simulation.step, "profile": np.ones(3)})


@pytest.mark.parametrize("batch", [1, 4])
def test_measurements_go_with_the_frames_as_the_converter_logs_them(
    tmp_path: Path, batch: int
) -> None:
    """Published scalars are sent with the frames batch (the last at the end): the rows and
    times the converter logs one at a time."""
    keep = MemoryRecord(EVERY, run_id="stand-in")
    rec = RerunRecorder(every=EVERY, frames_batch=batch)
    sim = granflow.Simulation(
        granflow.load_scene("small_hopper"),
        observers=[rec, Publisher(), keep],
        output_dir=tmp_path / "live",
    )
    sim.run(STEPS)
    sim.finish()
    live, converted = tmp_path / "live" / "run.rrd", tmp_path / "converted.rrd"
    convert_record(keep, converted)
    entity = f"/{rl.MEASUREMENTS}/probe/phi"
    values = _column(live, entity, "Scalars:scalars")
    assert values == {s: [0.5 * s] for s in range(0, STEPS + 1, 50)}
    assert values == _column(converted, entity, "Scalars:scalars")
    assert _times(live, entity) == _times(converted, entity)
    assert not _chunks(live, f"/{rl.MEASUREMENTS}/probe/profile")


def _all_rows(path: Path, entity: str, column: str) -> list[tuple[int, Any, Any]]:
    """(step, time, value) of every row of one entity's ``column``, two at a step included."""
    rows = []
    for chunk in _chunks(path, entity):
        batch = chunk.to_record_batch()
        if column in batch.schema.names:
            steps, times = batch.column(rl.STEP).to_pylist(), batch.column(rl.TIME).to_pylist()
            values = batch.column(column).to_pylist()
            rows += [r for r in zip(steps, times, values, strict=True) if r[2] is not None]
    return sorted(rows, key=lambda r: (r[0], str(r[2])))


@pytest.mark.parametrize("batch", [1, 4])
def test_events_go_with_the_frames_as_the_converter_logs_them(tmp_path: Path, batch: int) -> None:
    """Events are sent with the frames batch: every event's line and level at its step and
    time, as the converter logs them one at a time (discharges, the run's start and end)."""
    keep = MemoryRecord(1000, run_id="stand-in")
    rec = RerunRecorder(every=1000, frames_batch=batch)
    sim = granflow.Simulation(
        granflow.load_scene("small_hopper"), observers=[rec, keep], output_dir=tmp_path / "live"
    )
    sim.run(6000)
    sim.finish()
    live, converted = tmp_path / "live" / "run.rrd", tmp_path / "converted.rrd"
    convert_record(keep, converted)
    events = list(keep.events())
    assert sum(e["type"] == "discharged" for e in events) > 1
    for column in ("TextLog:text", "TextLog:level"):
        rows = _all_rows(live, "/" + rl.EVENTS, column)
        assert len(rows) == len(events)
        assert rows == _all_rows(converted, "/" + rl.EVENTS, column)
