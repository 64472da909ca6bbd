"""The command line keeps its promises: one line for every failure, outputs never stale."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from granflow.cli import main

TINY = ["small_hopper", "--steps", "20", "--set", "particles.count=10"]


def _one_error_line(capsys: pytest.CaptureFixture[str], *fragments: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for fragment in fragments:
        assert fragment in err[0]
    return err[0]


def test_a_negative_dt_is_refused_as_a_scene_value(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", *TINY, "--dt", "-1e-4"]) == 2
    _one_error_line(capsys, "scene.dt = -0.0001", "must be")


def test_a_bad_option_is_one_line_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", *TINY, "--steps", "many"]) == 2
    _one_error_line(capsys, "--steps")
    assert main(["frobnicate"]) == 2
    _one_error_line(capsys, "frobnicate")


@pytest.mark.parametrize("command", ["run", "export", "analyze"])
def test_an_out_under_a_regular_file_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    out = blocker / "sub"
    if command == "analyze":
        assert main(["run", *TINY, "--out", str(tmp_path / "rec")]) == 0
        capsys.readouterr()
        args = ["analyze", str(tmp_path / "rec" / "run.mcap")]
    elif command == "export":
        args = ["export", "lammps", "small_hopper"]
    else:
        args = ["run", *TINY, "--no-record"]
    assert main([*args, "--out", str(out)]) == 2
    _one_error_line(capsys, str(out))
    assert blocker.read_text() == "not a folder"


def test_a_folder_of_another_run_is_refused_unless_forced(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", *TINY, "--out", str(out)]) == 0
    (out / "analysis").mkdir()
    before = (out / "summary.json").read_text()
    capsys.readouterr()
    assert main(["run", *TINY, "--seed", "5", "--no-record", "--out", str(out)]) == 2
    _one_error_line(capsys, str(out), "--force")
    assert (out / "summary.json").read_text() == before
    assert main(["run", *TINY, "--seed", "5", "--no-record", "--out", str(out), "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert json.loads((out / "summary.json").read_text())["seed"] == 5


def test_force_never_clears_a_folder_that_is_not_a_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "thesis.tex").write_text("years of work")
    assert main(["run", *TINY, "--no-record", "--out", str(tmp_path), "--force"]) == 2
    _one_error_line(capsys, str(tmp_path))
    assert (tmp_path / "thesis.tex").read_text() == "years of work"


def test_rerun_writes_beside_the_live_recording(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", *TINY, "--out", str(out)]) == 0
    live = (out / "run.rrd").read_bytes()
    assert main(["rerun", str(out / "run.mcap")]) == 0
    assert (out / "run.rrd").read_bytes() == live
    converted = out / "run-converted.rrd"
    assert converted.stat().st_size > 0
    capsys.readouterr()
    assert main(["rerun", str(out / "run.mcap")]) == 2  # never replaced silently
    _one_error_line(capsys, str(converted), "--force")
    assert main(["rerun", str(out / "run.mcap"), "--force"]) == 0


def test_resume_refuses_a_physics_change(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", *TINY, "--out", str(out)]) == 0
    record = str(out / "run.mcap")
    capsys.readouterr()
    for extra in (["--set", "forces.cundall.mu=0.1"], ["--dt", "1e-4"], ["--seed", "9"]):
        assert main(["run", "--resume", record, "--steps", "10", *extra]) == 2
        _one_error_line(capsys, "--resume", "cannot change")
    assert main(["run", "fig1", "--resume", record, "--steps", "10"]) == 2
    _one_error_line(capsys, "fig1", "small_hopper")
    # what may change: steps, output, observers
    resumed = tmp_path / "more"
    args = ["run", "--resume", record, "--steps", "10", "--out", str(resumed)]
    assert main([*args, "--set", "observers.snapshots.at=[30]"]) == 0
    assert (resumed / "snapshots.npz").exists()


def test_the_suggested_dt_is_below_the_limit_and_says_why(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", *TINY, "--no-record", "--dt", "1e-3", "--out", str(tmp_path / "r")]) == 3
    line = _one_error_line(capsys, "try dt <=")
    suggested = float(line.split("try dt <=")[1].split()[0])
    limit = float(line.split("stable limit")[1].split()[0])
    assert 0.5 * limit <= suggested < limit
    assert "margin" in line


def test_an_impossible_fill_is_refused_at_once(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "fig1", "--set", "particles.count=100000", "--no-record"]) == 2
    _one_error_line(capsys, "particles.count = 100000", "area")
