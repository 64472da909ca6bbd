"""One run at a time in an output folder: a second run into a folder that another is writing
is refused, whatever --force says, and leaves the first run's files alone."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import granflow
from granflow import lock
from granflow.cli import main

RUN = [sys.executable, "-m", "granflow.cli", "run", "small_hopper", "--quiet"]


def _wait_for(path: Path, process: subprocess.Popen[str], timeout_s: float = 60.0) -> None:
    """Until ``path`` exists (the run is writing), or fail if ``process`` ends first."""
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, f"no {path} within {timeout_s:.0f} s"
        time.sleep(0.01)


def test_a_second_run_into_a_folder_being_written_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"
    first = subprocess.Popen(
        [*RUN, "--steps", "3000", "--seed", "5", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        _wait_for(out / "run.mcap", first)
        os.kill(first.pid, signal.SIGSTOP)  # held mid-run while the second one tries
        second = subprocess.run(
            [*RUN, "--steps", "200", "--seed", "6", "--out", str(out), "--force"],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        os.kill(first.pid, signal.SIGCONT)
        first_out, first_err = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
            first.wait()
    assert second.returncode == 2, second.stderr
    err = second.stderr.strip().splitlines()
    assert len(err) == 1, err
    assert "--out" in err[0] and str(out) in err[0] and f"PID {first.pid}" in err[0]
    assert first.returncode == 0, first_err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 3000 and summary["seed"] == 5  # the first run's, whole
    from granflow.record.reader import read_record

    record = read_record(out / "run.mcap")
    assert record.complete and record.summary["state_sha256"] == summary["state_sha256"]


TINY = ["run", "small_hopper", "--steps", "20", "--set", "particles.count=10", "--no-record"]


def _dead_pid() -> int:
    """The id of a process of this host that has ended."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _lock(folder: Path, **fields: object) -> Path:
    """A lock file in ``folder`` as another process would have left it."""
    holder = {"pid": os.getpid(), "host": socket.gethostname(), "started": "", "token": "t"}
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / lock.LOCK_FILE
    path.write_text(json.dumps(holder | fields) + "\n")
    return path


def _one_error_line(capsys: pytest.CaptureFixture[str], *fragments: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert all(fragment in err[0] for fragment in fragments), err[0]
    return err[0]


@pytest.mark.parametrize(
    "left",
    [
        pytest.param({"pid": "dead"}, id="dead-pid"),  # a killed run
        pytest.param(
            {"started": "1"},  # its PID is another process now
            id="reused-pid",
            marks=pytest.mark.skipif(
                not Path("/proc/self/stat").is_file(), reason="start times from /proc"
            ),
        ),
        pytest.param(  # another host's, not refreshed
            {"host": "elsewhere.example", "age": 2 * lock.LEASE_S}, id="other-host-stale"
        ),
        pytest.param({"text": ""}, id="half-written"),
    ],
)
def test_a_lock_whose_run_is_gone_is_taken_over(
    tmp_path: Path, left: dict[str, object], capsys: pytest.CaptureFixture[str]
) -> None:
    age = float(left.pop("age", 0.0))  # type: ignore[arg-type]
    if left.get("pid") == "dead":
        left["pid"] = _dead_pid()
    path = _lock(tmp_path, **{k: v for k, v in left.items() if k != "text"})
    if "text" in left:
        path.write_text(str(left["text"]))
        age = 2 * lock.WRITING_S
    if age:
        then = time.time() - age
        os.utime(path, (then, then))
    assert main([*TINY, "--out", str(tmp_path)]) == 0, capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]  # lock released


@pytest.mark.parametrize("host", ["here", "elsewhere.example"])
def test_a_lock_of_a_live_run_is_refused_even_with_force(
    tmp_path: Path, host: str, capsys: pytest.CaptureFixture[str]
) -> None:
    holder = {} if host == "here" else {"host": host}  # a fresh lock of another host is live
    path = _lock(tmp_path / "run", pid=os.getppid(), **holder)
    before = path.read_text()
    assert main([*TINY, "--out", str(tmp_path / "run"), "--force"]) == 2
    shown = socket.gethostname() if host == "here" else host
    _one_error_line(capsys, "--out", str(tmp_path / "run"), f"PID {os.getppid()} on {shown}")
    assert path.read_text() == before
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == [lock.LOCK_FILE]


def test_the_lock_is_released_when_the_run_fails_or_is_interrupted(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    unstable = ["run", "small_hopper", "--set", "forces.hertz.Y=20", "--no-record"]
    assert main([*unstable, "--out", str(tmp_path / "unstable")]) == 3
    assert not (tmp_path / "unstable" / lock.LOCK_FILE).exists()

    def interrupted(self: granflow.Simulation, steps: int | None = None) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(granflow.Simulation, "run", interrupted)
    assert main([*TINY, "--out", str(tmp_path / "stopped")]) == 130
    assert not (tmp_path / "stopped" / lock.LOCK_FILE).exists()
    capsys.readouterr()


def test_a_refused_run_leaves_neither_lock_nor_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "new" / "run"
    assert main(["run", "small_hopper", "--dt", "0.01", "--out", str(out)]) == 3  # pre-flight
    assert not (tmp_path / "new").exists()
    assert main([*TINY, "--out", str(tmp_path / "done")]) == 0
    assert main([*TINY, "--out", str(tmp_path / "done")]) == 2  # another run's files, no --force
    assert sorted(p.name for p in (tmp_path / "done").iterdir()) == ["summary.json"]
    capsys.readouterr()


def test_a_resumed_run_holds_its_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "a"
    assert main(["run", "small_hopper", "--steps", "100", "--out", str(run), "--quiet"]) == 0
    _lock(tmp_path / "b", pid=os.getppid())
    resume = ["run", "--resume", str(run / "run.mcap"), "--steps", "50", "--out"]
    assert main([*resume, str(tmp_path / "b")]) == 2
    _one_error_line(capsys, "--out", str(tmp_path / "b"), f"PID {os.getppid()}")
    assert not (tmp_path / "b" / "summary.json").exists()


def test_two_waiting_takers_of_one_lock_take_it_in_turn(tmp_path: Path) -> None:
    inside: list[int] = []
    overlaps: list[int] = []

    def take(k: int) -> None:
        with lock.folder_lock(tmp_path, wait=True):
            inside.append(k)
            if len(inside) > 1:
                overlaps.append(k)
            time.sleep(0.2)
            inside.remove(k)

    threads = [threading.Thread(target=take, args=(k,)) for k in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(30)
    assert not overlaps and not any(t.is_alive() for t in threads)
    assert not (tmp_path / lock.LOCK_FILE).exists()
