"""One run at a time in an output folder: a second run into a folder that another is writing
is refused, whatever --force says, and leaves the first run's files alone."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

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
