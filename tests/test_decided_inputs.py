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


WARNED = [  # what the run goes on with, and the field and the words of its one warning
    (
        "particles.positions=[[0.0, 5.0], [40.0, 5.0], [-30.0, 2.0], [0.0, -3.0]]",
        "particles.positions",
        ["3 of 4", "[40.0, 5.0]"],
    ),
    ("particles.width=0.48", "particles.width", ["0.1 d0"]),
    ("sources.outlet.opens_at=0.00131", "sources.outlet.opens_at", ["step 7", "0.0014"]),
    ("observers.snapshots.at=[0, 10, 100]", "observers.snapshots.at", ["100", "not be kept"]),
]
REFUSED = [  # what cannot give what was asked, and the words of its one error
    (["particles.positions=[]"], ["particles.positions = []", "nothing to simulate"]),
    (["hopper.height=8", "sources.refill.every=10"], ["sources.refill.band", "give band"]),
    (["observers.snapshots.at=[100, 200]"], ["observers.snapshots.at = [100, 200]", "step 20"]),
]


@pytest.mark.parametrize(("override", "field", "fragments"), WARNED)
def test_what_the_run_goes_on_with_is_warned_about(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    override: str,
    field: str,
    fragments: list[str],
) -> None:
    assert main([*TINY, "--set", override, "--out", str(tmp_path / "run")]) == 0
    warned = [line for line in _lines(capsys) if field in line]
    assert len(warned) == 1 and all(f in warned[0] for f in fragments), warned


@pytest.mark.parametrize(("overrides", "fragments"), REFUSED)
def test_what_cannot_be_given_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], overrides: list[str], fragments: list[str]
) -> None:
    sets = [arg for override in overrides for arg in ("--set", override)]
    assert main([*TINY, *sets, "--out", str(tmp_path / "run")]) == 2
    (line,) = _lines(capsys)
    assert all(f in line for f in fragments), line
    assert not (tmp_path / "run").exists()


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
