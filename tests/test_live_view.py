"""Watching runs: the live recording matches the converted one, a viewer that goes away or
never comes costs the run nothing, and ``view`` fails loudly where it cannot show a run."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import time
import urllib.request
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr
from granflow_builtins.record_mcap import McapRecorder
from granflow_builtins.record_rerun import RerunRecorder

import granflow
from granflow.cli import main
from granflow.record import viewer
from granflow.record.rerun_convert import convert_record, read_rrd_points

STEPS = 1500

# Columns that say when and how a row was logged, not what the run holds.
_BOOKKEEPING = ("rerun.controls.RowId", "step", "time", "log_time", "log_tick")


def _contents(path: Path) -> dict[str, dict[tuple[Any, str], list[Any]]]:
    """Entity -> (step, column) -> the values logged there, in order."""
    out: dict[str, dict[tuple[Any, str], list[Any]]] = defaultdict(lambda: defaultdict(list))
    for chunk in rr.chunk.RrdReader(path).stream():
        batch = chunk.to_record_batch()
        names = batch.schema.names
        steps = batch.column("step").to_pylist() if "step" in names else [None] * batch.num_rows
        for name in names:
            if name in _BOOKKEEPING or name.startswith("RecordingInfo:"):
                continue
            for step, value in zip(steps, batch.column(name).to_pylist(), strict=True):
                if value is not None:
                    out[chunk.entity_path][(step, name)].append(value)
    return out


def _same(a: Any, b: Any) -> bool:
    """Equal, NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def _run(out: Path | None, **rerun: Any) -> granflow.Simulation:
    sim = granflow.Simulation(
        granflow.load_scene("small_hopper"),
        observers=[McapRecorder(), RerunRecorder(**rerun)],
        output_dir=out,
    )
    sim.run(STEPS)
    sim.finish()
    return sim


def test_live_and_converted_recordings_hold_the_same(tmp_path: Path) -> None:
    _run(tmp_path)
    from granflow.record.reader import read_record

    converted = convert_record(read_record(tmp_path / "run.mcap"), tmp_path / "converted.rrd")
    live, conv = _contents(tmp_path / "run.rrd"), _contents(converted)
    assert sorted(live) == sorted(conv)
    assert "/stats/outflow_rate" in live
    for entity in live:
        if entity == "/run":  # the same scene; each recorder names the run its own way
            texts = [json.loads(d[entity][(None, "TextDocument:text")][0][0]) for d in (live, conv)]
            assert [{k: v for k, v in t.items() if k != "run_id"} for t in texts] == [
                {k: v for k, v in texts[1].items() if k != "run_id"}
            ] * 2
            continue
        if entity == "/events":
            # The MCAP recorder writes its final checkpoint after the run has ended; that
            # event reaches no other observer.
            final = conv[entity][(STEPS, "TextLog:text")]
            assert final[-1][0].startswith(f"checkpoint at step {STEPS}")
            final.pop()
            conv[entity][(STEPS, "TextLog:level")].pop()
        assert sorted(live[entity], key=str) == sorted(conv[entity], key=str), entity
        for key, values in live[entity].items():
            assert _same(values, conv[entity][key]), (entity, key)


def test_a_viewer_that_never_connects_leaves_the_run_alone(tmp_path: Path) -> None:
    nobody = f"rerun+http://{viewer.HOST}:{viewer.free_port()}/proxy"
    sim = _run(tmp_path, stream_to=nobody)
    points = read_rrd_points(tmp_path / "run.rrd")
    assert sorted(points) == list(range(0, STEPS + 1, 100))
    np.testing.assert_array_equal(points[STEPS].real, sim.state.live()[1].real.astype(np.float32))


def test_a_viewer_closed_during_the_run_leaves_it_alone(tmp_path: Path) -> None:
    served = viewer.start_web()
    try:

        class CloseTheViewer(granflow.Observer):
            trigger = granflow.Periodic(500)

            def observe(self, simulation: granflow.Simulation) -> None:
                if simulation.step == 500:
                    served.stop()

        sim = granflow.Simulation(
            granflow.load_scene("small_hopper"),
            observers=[RerunRecorder(stream_to=served.grpc_url), CloseTheViewer()],
            output_dir=tmp_path,
        )
        sim.run(STEPS)
        sim.finish()
    finally:
        served.stop()
    assert served.process.poll() is not None
    assert sorted(read_rrd_points(tmp_path / "run.rrd")) == list(range(0, STEPS + 1, 100))


def test_a_run_without_particles_logs_no_rerun_warning(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    before = rr.strict_mode()
    rr.set_strict_mode(True)  # a logging mistake raises instead of warning
    try:
        scene = granflow.load_scene("small_hopper", ["particles.count=0"])
        sim = granflow.Simulation(scene, observers=[RerunRecorder()], output_dir=tmp_path)
        sim.run(300)
        sim.finish()
    finally:
        rr.set_strict_mode(before)
    assert read_rrd_points(tmp_path / "run.rrd")[300].size == 0
    assert "warn" not in capfd.readouterr().err.lower()


def test_view_without_a_display_exits_2_with_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    _run(tmp_path)
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no display" in err[0] and "--web" in err[0]


def test_view_of_a_folder_without_a_record_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(["run", "small_hopper", "--steps", "10", "--no-record", "--out", str(tmp_path)]) == 0
    )
    capsys.readouterr()
    assert main(["view", str(tmp_path), "--web"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no run.rrd or run.mcap" in err[0]


def test_view_web_serves_the_run_on_localhost(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _run(tmp_path)
    (tmp_path / "run.rrd").unlink()  # served from the MCAP, converted on the way
    assert main(["view", str(tmp_path), "--web"]) == 0
    line = capsys.readouterr().out.strip()
    url, pid = line.split(" at ")[1].split()[0], int(line.rsplit("kill ", 1)[1].rstrip(")"))
    try:
        assert url.startswith(f"http://{viewer.HOST}:")
        with urllib.request.urlopen(url, timeout=10) as page:
            assert b"<html" in page.read().lower()
        assert (tmp_path / "run-converted.rrd").is_file()
    finally:
        os.killpg(pid, signal.SIGTERM)


def _served_pid(capsys: pytest.CaptureFixture[str]) -> int:
    """The viewer's process id, from the line ``view --web`` prints."""
    line = capsys.readouterr().out.strip()
    return int(line.rsplit("kill ", 1)[1].rstrip(")"))


def _cpu_s(pid: int) -> float:
    """User plus system CPU seconds that process ``pid`` has used so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc/PID/stat")
def test_a_served_recording_idles_without_a_browser(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _run(tmp_path)
    assert main(["view", str(tmp_path), "--web"]) == 0
    pid = _served_pid(capsys)
    try:
        time.sleep(2.0)  # past its start
        before, t0 = _cpu_s(pid), time.monotonic()
        time.sleep(3.0)
        used, wall = _cpu_s(pid) - before, time.monotonic() - t0
        assert used < 0.2 * wall, f"the viewer used {used:.2f} s of CPU in {wall:.2f} s"
    finally:
        os.killpg(pid, signal.SIGTERM)


def _saved_from(grpc_url: str, path: Path, timeout_s: float = 30.0) -> Path:
    """What a viewer's server at ``grpc_url`` holds, saved to ``path`` by a Rerun client
    of its own (on 127.0.0.1, stopped here) once the file has stopped growing."""
    port = viewer.free_port()
    saver = subprocess.Popen(
        [viewer.rerun_binary(), "--bind", viewer.HOST, "--port", str(port)]
        + ["--save", str(path), grpc_url],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline, size = time.monotonic() + timeout_s, -1
        while time.monotonic() < deadline:
            time.sleep(0.5)
            now = path.stat().st_size if path.is_file() else -1
            if now > 0 and now == size:
                return path
            size = now
        pytest.fail(f"nothing came from {grpc_url} within {timeout_s:.0f} s")
    finally:
        os.killpg(saver.pid, signal.SIGTERM)
        saver.wait(10)


def test_a_served_recording_holds_the_files_recording_and_blueprint(tmp_path: Path) -> None:
    _run(tmp_path)
    source = tmp_path / "run.rrd"
    served = viewer.start_web(source)
    try:
        saved = _saved_from(served.grpc_url, tmp_path / "saved.rrd")
    finally:
        served.stop()
    with pytest.warns(Warning, match="no footer"):  # a copy of a stream has no footer
        stores, got = rr.chunk.RrdReader(saved), _contents(saved)
    original, sent = rr.chunk.RrdReader(source), _contents(source)
    assert stores.recordings() == original.recordings()  # one recording, the file's
    assert len(stores.blueprints()) == len(original.blueprints()) == 1
    assert sorted(sent) == sorted(got)
    for entity, values in sent.items():
        assert sorted(values, key=str) == sorted(got[entity], key=str), entity
        assert all(_same(v, got[entity][key]) for key, v in values.items()), entity


def test_view_of_a_damaged_recording_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    damaged = tmp_path / "run.rrd"
    damaged.write_bytes(b"not a recording")
    assert main(["view", str(damaged), "--web"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(damaged) in err[0] and "not a Rerun recording" in err[0]


def test_run_view_needs_the_rerun_recording(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["run", "small_hopper", "--steps", "10", "--no-record", "--view", "web"]
    assert main(argv) == 2
    assert "--view" in capsys.readouterr().err


def test_a_viewer_that_fails_to_start_makes_view_exit_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    broken = tmp_path / "rerun"
    broken.write_text("#!/bin/sh\necho 'no GPU adapter found' >&2\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setenv("RERUN_CLI_PATH", str(broken))
    monkeypatch.setenv("DISPLAY", ":0")
    _run(tmp_path / "run")
    for argv in (["view", str(tmp_path / "run")], ["view", str(tmp_path / "run"), "--web"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "did not start: no GPU adapter found" in err[0]


def test_run_view_web_prints_where_to_watch_and_leaves_the_viewer_up(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["run", "small_hopper", "--steps", "300", "--out", str(tmp_path), "--quiet"]
    assert main([*argv, "--view", "web"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    url = lines[0].removeprefix("watch the run at ")
    assert url.startswith(f"http://{viewer.HOST}:") and url in lines[-1]
    pid = int(lines[-1].rsplit("kill ", 1)[1].rstrip(")"))
    try:
        with urllib.request.urlopen(url, timeout=10) as page:
            assert b"<html" in page.read().lower()
    finally:
        os.killpg(pid, signal.SIGTERM)
    assert sorted(read_rrd_points(tmp_path / "run.rrd")) == [0, 100, 200, 300]
