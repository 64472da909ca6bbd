"""Inputs whose right answer had to be decided, each answered as the README says: a warning
where the run can go on and the user should know, a refusal (exit 2, one line naming the
field) where it cannot give what was asked."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from granflow.cli import main

TINY = ["run", "small_hopper", "--steps", "20", "--set", "particles.count=10", "--no-record"]


def _lines(capsys: pytest.CaptureFixture[str]) -> list[str]:
    return capsys.readouterr().err.strip().splitlines()


def test_explicit_particles_outside_the_hopper_are_warned_about(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    positions = "particles.positions=[[0.0, 5.0], [40.0, 5.0], [-30.0, 2.0], [0.0, -3.0]]"
    code = main([*TINY, "--set", positions, "--out", str(tmp_path / "run")])
    assert code == 0
    warned = [line for line in _lines(capsys) if "particles.positions" in line]
    assert len(warned) == 1 and "3 of 4" in warned[0] and "[40.0, 5.0]" in warned[0], warned


def test_no_particles_at_all_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*TINY, "--set", "particles.positions=[]", "--out", str(tmp_path / "r")]) == 2
    (line,) = _lines(capsys)
    assert "particles.positions = []" in line and "nothing to simulate" in line
    assert not (tmp_path / "r").exists()


def test_a_width_past_the_truncation_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*TINY, "--set", "particles.width=0.48", "--out", str(tmp_path / "r")]) == 0
    warned = [line for line in _lines(capsys) if "particles.width" in line]
    assert len(warned) == 1 and "0.1 d0" in warned[0], warned


def test_a_gate_time_between_steps_says_when_it_opens(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [*TINY, "--set", "sources.outlet.opens_at=0.00131", "--out", str(tmp_path / "r")]
    assert main(args) == 0
    warned = [line for line in _lines(capsys) if "sources.outlet.opens_at" in line]
    assert len(warned) == 1 and "step 7" in warned[0] and "0.0014" in warned[0], warned


def test_a_default_refill_band_that_is_empty_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [*TINY, "--set", "hopper.height=8", "--set", "sources.refill.every=10"]
    assert main([*args, "--out", str(tmp_path / "r")]) == 2
    (line,) = _lines(capsys)
    assert "sources.refill.band" in line and "give band" in line, line


def test_snapshots_that_all_lie_past_the_end_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [*TINY, "--set", "observers.snapshots.at=[100, 200]", "--out", str(tmp_path / "r")]
    assert main(args) == 2
    (line,) = _lines(capsys)
    assert "observers.snapshots.at = [100, 200]" in line and "step 20" in line, line
    assert not (tmp_path / "r").exists()


def test_snapshots_partly_past_the_end_are_named_in_a_warning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [*TINY, "--set", "observers.snapshots.at=[0, 10, 100]", "--out", str(tmp_path / "r")]
    assert main(args) == 0
    warned = [line for line in _lines(capsys) if "observers.snapshots.at" in line]
    assert len(warned) == 1 and "100" in warned[0] and "not be kept" in warned[0], warned


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--out", ""], "--out = ''"),
        (["--set", 'scene.name="../../outside"'], "scene.name = '../../outside'"),
        (["--set", 'scene.name="/tmp/elsewhere"'], "scene.name = '/tmp/elsewhere'"),
    ],
)
def test_outputs_never_leave_their_folder_unasked(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    args: list[str],
    fragment: str,
) -> None:
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    assert main([*TINY, *args]) == 2
    (line,) = _lines(capsys)
    assert fragment in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]
    assert list((tmp_path / "work").iterdir()) == []


def test_a_study_into_a_runs_folder_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "run"
    assert main([*TINY, "--out", str(run)]) == 0
    before = {p.name: p.read_bytes() for p in run.iterdir()}
    capsys.readouterr()
    spec = tmp_path / "tiny.toml"
    spec.write_text('[sweep]\nscene = "small_hopper"\nsteps = 5\nseeds = [1]\n')
    assert main(["sweep", str(spec), "--out", str(run), "--quiet"]) == 2
    (line,) = _lines(capsys)
    assert f"--out = '{run}'" in line and "summary.json" in line, line
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before


@pytest.mark.parametrize("command", [["run"], ["sweep"], ["export", "lammps"]])
def test_a_folder_given_as_a_scene_or_study_is_a_directory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: list[str]
) -> None:
    folder = tmp_path / "scene.toml"
    folder.mkdir()
    assert main([*command, str(folder), "--out", str(tmp_path / "out")]) == 2
    (line,) = _lines(capsys)
    assert str(folder) in line and "is a directory" in line, line


def test_a_clean_run_warns_about_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*TINY, "--out", str(tmp_path / "r")]) == 0
    assert _lines(capsys) == []
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["steps"] == 20
