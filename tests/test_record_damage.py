"""A run record damaged in the middle: a few bytes changed in an early chunk or inside the
last checkpoint, in a complete file (with its summary section) and in one cut short by a
killed writer (without it). What is intact is used, and a resumed run matches the straight
run bit for bit."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest
from mcap.reader import make_reader

from granflow.cli import main
from granflow.record.schema import checkpoint_name

STEPS = 2000  # the recorded run: checkpoints at 0, 500, 1000, 1500 and 2000
RECORDING = [
    "--quiet",
    "--no-record",
    "--set",
    "observers.mcap.checkpoint_every=500",
    "--set",
    "observers.mcap.frames_every=20",
    "--set",
    "observers.mcap.chunk_size=8192",  # about a hundred chunks
]


@dataclass(frozen=True)
class Layout:
    """Where a complete record's chunks and attachments lie (from its summary section)."""

    chunks: list[tuple[int, int]]  # (offset of the record, length of the record)
    attachments: dict[str, tuple[int, int]]


def _layout(path: Path) -> Layout:
    with open(path, "rb") as handle:
        summary = make_reader(handle).get_summary()
    assert summary is not None
    chunks = sorted((c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes)
    attachments = {a.name: (a.offset, a.length) for a in summary.attachment_indexes}
    return Layout(chunks, attachments)


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``rec``: a recorded run of STEPS steps; ``longer``: the same scene run 500 steps
    further without a record."""
    root = tmp_path_factory.mktemp("damage")
    assert (
        main(["run", "small_hopper", "--steps", str(STEPS), "--out", str(root / "rec")] + RECORDING)
        == 0
    )
    longer = ["run", "small_hopper", "--steps", str(STEPS + 500), "--out", str(root / "longer")]
    assert main([*longer, "--quiet", "--no-record"]) == 0
    return root


def _hash(folder: Path) -> str:
    return json.loads((folder / "summary.json").read_text())["state_sha256"]


def _flip(data: bytearray, offset: int, count: int = 32) -> None:
    """Change ``count`` bytes from ``offset`` on."""
    data[offset : offset + count] = bytes(b ^ 0xFF for b in data[offset : offset + count])


def _checkpoint(layout: Layout, step: int) -> tuple[int, int]:
    return layout.attachments[checkpoint_name(step)]


def _cut_after(data: bytearray, layout: Layout, step: int) -> bytearray:
    """The file a writer killed halfway through the chunk after checkpoint ``step`` leaves."""
    offset, length = _checkpoint(layout, step)
    start, size = next(c for c in layout.chunks if c[0] > offset + length)
    return data[: start + size // 2]


def _resume(path: Path, steps: int, out: Path, capsys: pytest.CaptureFixture[str]) -> list[str]:
    code = main(["run", "--resume", str(path), "--steps", str(steps), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.splitlines()
    assert code == 0, err
    return err


@pytest.mark.parametrize("where", ["inside", "at_its_start"])
@pytest.mark.parametrize("ending", ["complete", "killed"])
def test_resume_past_a_damaged_early_chunk(
    runs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], ending: str, where: str
) -> None:
    record = runs / "rec" / "run.mcap"
    layout = _layout(record)
    data = bytearray(record.read_bytes())
    start, length = layout.chunks[5]  # frames of the first hundred steps
    _flip(data, start + (length // 2 if where == "inside" else 0))
    if ending == "killed":
        data, newest, final, straight = _cut_after(data, layout, 1500), 1500, STEPS, "rec"
    else:
        newest, final, straight = STEPS, STEPS + 500, "longer"
    damaged = tmp_path / "run.mcap"
    damaged.write_bytes(data)

    err = _resume(damaged, final - newest, tmp_path / "resumed", capsys)
    assert _hash(tmp_path / "resumed") == _hash(runs / straight)
    assert len(err) == 1 and err[0].startswith("granflow: warning: "), err
    assert "damaged" in err[0] and f"step {newest}" in err[0] and f"byte {start}" in err[0]


@pytest.mark.parametrize("ending", ["complete", "killed"])
def test_resume_from_the_newest_intact_checkpoint(
    runs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], ending: str
) -> None:
    record = runs / "rec" / "run.mcap"
    layout = _layout(record)
    data = bytearray(record.read_bytes())
    last = STEPS if ending == "complete" else 1500
    if ending == "killed":
        data = _cut_after(data, layout, last)
    offset, length = _checkpoint(layout, last)
    _flip(data, offset + length // 2)  # inside the checkpoint's data
    damaged = tmp_path / "run.mcap"
    damaged.write_bytes(data)

    resumed_from = last - 500
    err = _resume(damaged, STEPS - resumed_from, tmp_path / "resumed", capsys)
    assert _hash(tmp_path / "resumed") == _hash(runs / "rec")
    assert len(err) == 1 and err[0].startswith("granflow: warning: "), err
    assert f"checkpoint at step {last}" in err[0] and f"step {resumed_from}" in err[0]


def test_a_killed_record_resumes_as_before(
    runs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    record = runs / "rec" / "run.mcap"
    cut = tmp_path / "run.mcap"
    cut.write_bytes(_cut_after(bytearray(record.read_bytes()), _layout(record), 1500))
    assert _resume(cut, STEPS - 1500, tmp_path / "resumed", capsys) == []  # nothing to say
    assert _hash(tmp_path / "resumed") == _hash(runs / "rec")


def test_no_intact_checkpoint_is_one_line(
    runs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    record = runs / "rec" / "run.mcap"
    layout = _layout(record)
    data = bytearray(record.read_bytes())
    for step in range(0, STEPS + 1, 500):
        offset, length = _checkpoint(layout, step)
        _flip(data, offset + length // 2)
    damaged = tmp_path / "run.mcap"
    damaged.write_bytes(data)
    code = main(["run", "--resume", str(damaged), "--steps", "10", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("granflow: error: --resume"), err
    assert "no intact checkpoint" in err[0] and f"step {STEPS}" in err[0]
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("ending", ["complete", "killed"])
def test_damage_anywhere_leaves_only_true_records(runs: Path, tmp_path: Path, ending: str) -> None:
    """Wherever 32 bytes change, what is read is what was written (or the file is refused
    in one ValueError, if the run's identity is lost): never a frame or checkpoint that
    differs from the original."""
    import numpy as np

    from granflow.record.reader import read_record

    record = runs / "rec" / "run.mcap"
    layout = _layout(record)
    original = bytearray(record.read_bytes())
    if ending == "killed":
        original = _cut_after(original, layout, 1500)
    whole = tmp_path / "whole.mcap"
    whole.write_bytes(original)
    truth = read_record(whole)
    frames = {f.step: f for f in truth.frames()}
    blobs = dict(truth.checkpoints())
    damaged = tmp_path / "run.mcap"
    seen = 0  # damage found (bytes the reader does not use may change unseen)
    for offset in np.linspace(8, len(original) - 32, 41).astype(int):
        data = bytearray(original)
        _flip(data, int(offset))
        damaged.write_bytes(data)
        try:
            got = read_record(damaged)
        except ValueError as exc:
            assert "no granflow run information" in str(exc) or "not an MCAP" in str(exc)
            continue
        seen += bool(got.recovery.damaged)
        steps = [f.step for f in got.frames()]
        assert steps == sorted(steps) and set(steps) <= set(frames)
        for frame in got.frames():
            np.testing.assert_array_equal(frame.pos, frames[frame.step].pos)
            np.testing.assert_array_equal(frame.ids, frames[frame.step].ids)
        for step, blob in got.checkpoints():
            assert blob == blobs[step]
        assert len(list(got.events())) <= len(list(truth.events()))
    assert seen >= 30


@pytest.mark.parametrize("command", ["analyze", "rerun"])
def test_analyze_and_rerun_say_how_much_they_used(
    runs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    record = runs / "rec" / "run.mcap"
    layout = _layout(record)
    whole = bytearray(record.read_bytes())
    start, length = layout.chunks[5]
    damaged = bytearray(whole)
    _flip(damaged, start + length // 2)
    cut = len(_cut_after(whole, layout, 1500))
    kept = sum(1 for offset, size in layout.chunks if offset + size <= cut)  # before the cut
    said = {}
    for name, data in (
        ("damaged", damaged),
        ("killed", _cut_after(whole, layout, 1500)),
        ("killed_damaged", _cut_after(damaged, layout, 1500)),
    ):
        path = tmp_path / f"{name}.mcap"
        path.write_bytes(data)
        out = tmp_path / (f"{name}.rrd" if command == "rerun" else name)
        assert main([command, str(path), "--out", str(out)]) == 0
        err = capsys.readouterr().err.splitlines()
        assert all(line.startswith("granflow: warning: ") for line in err), err
        about = [line for line in err if str(path) in line]  # analyze says more besides
        assert len(about) == 1 and about[0].startswith(f"granflow: warning: {path} "), err
        said[name] = about[0]
    total = len(layout.chunks)
    assert (
        f"used {total - 1} of {total} chunks; 1 damaged chunk skipped at byte {start}"
        in (said["damaged"])
    )
    assert "killed" not in said["damaged"] and "cut short" not in said["damaged"]
    assert "cut short" in said["killed"] and f"used {kept} chunks" in said["killed"]
    assert "damaged" not in said["killed"]
    both = said["killed_damaged"]
    assert "cut short" in both and f"used {kept - 1} chunks" in both and f"byte {start}" in both


def test_a_killed_record_damaged_in_its_first_chunk_keeps_its_messages(
    runs: Path, tmp_path: Path
) -> None:
    """The first chunk is where the channels are declared: without a summary section to
    repeat them, the messages of every later chunk must still be readable."""
    from granflow.record.reader import read_record

    record = runs / "rec" / "run.mcap"
    layout = _layout(record)
    whole = _cut_after(bytearray(record.read_bytes()), layout, 1500)
    damaged = bytearray(whole)
    start, length = layout.chunks[0]
    _flip(damaged, start + length // 2)
    (tmp_path / "whole.mcap").write_bytes(whole)
    (tmp_path / "damaged.mcap").write_bytes(damaged)
    truth, got = read_record(tmp_path / "whole.mcap"), read_record(tmp_path / "damaged.mcap")
    assert [d.offset for d in got.recovery.damaged] == [start]
    steps = [f.step for f in truth.frames()]
    assert [f.step for f in got.frames()] == steps and len(steps) > 50
    assert [s.step for s in got.statistics()] == [s.step for s in truth.statistics()]
    assert list(got.events()) == list(truth.events())
