"""A recording run whose disk fills: it ends at once with exit 2 and one line naming the
file, keeps what was written (the MCAP up to its last whole record, readable and
resumable) and writes no summary.json."""

from __future__ import annotations

import errno
import gc
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import granflow.record.writer
from granflow.cli import main
from granflow.record.reader import read_record

NO_SPACE = os.strerror(errno.ENOSPC)
RECORDING = ["--quiet", "--set", "observers.mcap.checkpoint_every=500"]


class _FillingFile:
    """A file on a disk that fills after ``room`` bytes: the write that crosses it puts
    what fits, the next one fails with ENOSPC, as on a full disk."""

    def __init__(self, raw: Any, room: int) -> None:
        self._raw, self._room = raw, room

    def write(self, data: bytes | memoryview) -> int:
        if self._room <= 0:
            raise OSError(errno.ENOSPC, NO_SPACE)
        written = self._raw.write(memoryview(data)[: self._room])
        self._room -= written
        return written

    def __getattr__(self, name: str) -> Any:
        return getattr(self._raw, name)


def _disk_fills(monkeypatch: pytest.MonkeyPatch, module: Any, name: str, room: int) -> None:
    """Files called ``name`` that ``module`` opens for writing fill after ``room`` bytes."""
    real = open

    def filling_open(path: Any, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        handle = real(path, mode, *args, **kwargs)
        return _FillingFile(handle, room) if Path(path).name == name and "w" in mode else handle

    monkeypatch.setattr(module, "open", filling_open, raising=False)


def _straight(root: Path, steps: int) -> str:
    out = root / f"straight-{steps}"
    assert (
        main(
            [
                "run",
                "small_hopper",
                "--steps",
                str(steps),
                "--out",
                str(out),
                "--quiet",
                "--no-record",
            ]
        )
        == 0
    )
    return json.loads((out / "summary.json").read_text())["state_sha256"]


def test_a_full_disk_under_the_mcap_ends_the_run_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    unraisable: list[Any] = []
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    _disk_fills(monkeypatch, granflow.record.writer, "run.mcap", 200_000)
    out = tmp_path / "run"
    code = main(
        ["run", "small_hopper", "--steps", "2000", "--out", str(out), "--no-record", *RECORDING]
    )
    gc.collect()  # the recorder is gone: nothing may be left to report
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and err == [f"granflow: error: {out / 'run.mcap'}: {NO_SPACE}"], err
    assert unraisable == []
    assert not (out / "summary.json").exists()  # the run did not finish

    monkeypatch.undo()
    record = read_record(out / "run.mcap")
    assert not record.complete and record.recovery.lost_bytes == 0  # whole records only
    last = record.checkpoint_steps()[-1]
    assert record.checkpoint_steps() == list(range(0, last + 1, 500)) and last >= 500
    resumed = tmp_path / "resumed"
    args = ["run", "--resume", str(out / "run.mcap"), "--steps", str(2000 - last)]
    assert main([*args, "--out", str(resumed), "--quiet"]) == 0
    got = json.loads((resumed / "summary.json").read_text())["state_sha256"]
    assert got == _straight(tmp_path, 2000)


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_a_full_disk_under_the_rrd_ends_the_run_in_one_line(tmp_path: Path) -> None:
    """The .rrd on /dev/full (every write fails with ENOSPC), in a process of its own: the run
    must end by itself, well within the timeout, and the MCAP record stays readable."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "full.rrd").symlink_to("/dev/full")
    command = [
        sys.executable,
        "-m",
        "granflow",
        "run",
        "small_hopper",
        "--steps",
        "3000",
        "--out",
        str(out),
        *RECORDING,
        "--set",
        'observers.rerun.file="full.rrd"',
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    err = result.stderr.splitlines()
    assert result.returncode == 2 and err == [f"granflow: error: {out / 'full.rrd'}: {NO_SPACE}"], (
        result.stderr
    )
    assert not (out / "summary.json").exists()
    record = read_record(out / "run.mcap")  # closed as a run that did not finish
    assert record.complete and record.summary is None


def test_a_disk_that_fills_under_the_rrd_mid_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The .rrd's disk fills after 60 kB: the run ends with the file's name (at the
    recorder's next step, or at its end if the run got there first), the .rrd keeps what
    reached it and the MCAP record is closed whole."""
    import granflow.record.rrd_file

    unraisable: list[Any] = []
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    _disk_fills(monkeypatch, granflow.record.rrd_file, "run.rrd", 60_000)
    out = tmp_path / "run"
    code = main(["run", "small_hopper", "--steps", "3000", "--out", str(out), *RECORDING])
    gc.collect()
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and err == [f"granflow: error: {out / 'run.rrd'}: {NO_SPACE}"], err
    assert unraisable == [] and not (out / "summary.json").exists()
    assert (out / "run.rrd").stat().st_size == 60_000
    monkeypatch.undo()
    record = read_record(out / "run.mcap")
    assert record.recovery.intact and record.checkpoint_steps()[0] == 0
