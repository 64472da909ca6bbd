"""Files read back: a damaged, truncated or pickled file, a missing one or a folder where a
file belongs is one line naming it, exit code 2; granflow never loads a pickle."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from granflow import checkpoint
from granflow.cli import main
from granflow.errors import SceneError

TINY = ["small_hopper", "--steps", "20", "--set", "particles.count=10"]
SNAPSHOTS = ["--set", "observers.snapshots.at=[0, 20]"]


def _one_error_line(capsys: pytest.CaptureFixture[str], *fragments: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert all(fragment in err[0] for fragment in fragments), err[0]
    return err[0]


def _damage(path: Path, how: str) -> None:
    """Spoil the .npz file ``path`` in one of the ways a file gets spoilt."""
    whole = path.read_bytes()
    if how == "truncated":
        path.write_bytes(whole[: len(whole) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "not-npz":
        path.write_bytes(b"hello, this is not an archive of arrays\n" * 4)
    else:  # an object array: only a pickle can hold it
        np.savez(path, steps=np.array([0]), wall_pos=np.array([None, 1.0], dtype=object))


HOW = ["truncated", "empty", "not-npz", "object-array"]


@pytest.mark.parametrize("how", HOW)
def test_plot_of_a_damaged_snapshots_file_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], how: str
) -> None:
    run = tmp_path / "run"
    assert main(["run", *TINY, *SNAPSHOTS, "--no-record", "--out", str(run), "--quiet"]) == 0
    _damage(run / "snapshots.npz", how)
    capsys.readouterr()
    assert main(["plot", str(run)]) == 2
    _one_error_line(capsys, str(run / "snapshots.npz"))
    assert not (run / "snapshots.png").exists()


@pytest.mark.parametrize("how", ["truncated", "not-npz", "object-array"])
def test_a_damaged_checkpoint_is_a_value_error(tmp_path: Path, how: str) -> None:
    import granflow

    sim = granflow.Simulation(granflow.load_scene("small_hopper", ["particles.count=10"]))
    sim.start()  # a run is checkpointed once it has started
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(sim.checkpoint())
    _damage(path, how)
    with pytest.raises(ValueError, match="not a granflow checkpoint"):
        checkpoint.read(path.read_bytes())


@pytest.mark.parametrize("how", HOW)
def test_damaged_analysis_arrays_of_a_study_run_name_the_file(tmp_path: Path, how: str) -> None:
    from granflow.paper.runs import _arrays

    path = tmp_path / "analysis.npz"
    buffer = io.BytesIO()
    np.savez_compressed(buffer, spectrum=np.arange(100.0))
    path.write_bytes(buffer.getvalue())
    _damage(path, how)
    with pytest.raises(SceneError, match=str(path)):
        _arrays(tmp_path)


@pytest.mark.parametrize("what", ["no-snapshots", "no-folder", "a-file"])
def test_plot_without_snapshots_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], what: str
) -> None:
    run = tmp_path / "run"
    if what == "no-snapshots":
        assert main(["run", *TINY, "--no-record", "--out", str(run), "--quiet"]) == 0
        expected = [str(run / "snapshots.npz"), "no such file", "[observers.snapshots]"]
    elif what == "a-file":
        run.write_text("not a run folder")
        expected = [str(run), "not a run folder"]
    else:
        expected = [str(run), "no such folder"]
    capsys.readouterr()
    assert main(["plot", str(run)]) == 2
    _one_error_line(capsys, *expected)


def test_plot_of_snapshots_without_a_frame_names_the_array(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "run"
    assert main(["run", *TINY, *SNAPSHOTS, "--no-record", "--out", str(run), "--quiet"]) == 0
    with np.load(run / "snapshots.npz") as data:
        kept = {name: data[name] for name in data.files if name != "diam_1"}
    np.savez(run / "snapshots.npz", **kept)
    capsys.readouterr()
    assert main(["plot", str(run)]) == 2
    _one_error_line(capsys, str(run / "snapshots.npz"), "'diam_1'")


FOLDER_FOR_A_FILE = [
    "plot",
    "analyze",
    "rerun",
    "rerun-out",
    "resume",
    "view-run.rrd",
    "view-converted",
    "view-empty",
    "scene",
    "sweep-spec",
    "reproduce-readme",
]


@pytest.mark.parametrize("command", FOLDER_FOR_A_FILE)
def test_a_folder_where_a_file_belongs_is_called_a_directory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    run = tmp_path / "run"
    assert main(["run", *TINY, "--out", str(run), "--quiet"]) == 0
    capsys.readouterr()
    folder = tmp_path / "folder.mcap"
    args: list[str] = {
        "plot": ["plot", str(run)],
        "analyze": ["analyze", str(folder)],
        "rerun": ["rerun", str(folder), "--out", str(tmp_path / "x.rrd")],
        "rerun-out": ["rerun", str(run / "run.mcap"), "--out", str(folder)],
        "resume": ["run", "--resume", str(folder), "--out", str(tmp_path / "more")],
        "view-run.rrd": ["view", str(folder.parent / "v"), "--web"],
        "view-converted": ["view", str(run / "run.mcap"), "--web"],
        "view-empty": ["view", str(folder), "--web"],
        "scene": ["run", str(tmp_path / "folder.toml"), "--out", str(tmp_path / "s")],
        "sweep-spec": ["sweep", str(tmp_path / "folder.toml"), "--out", str(tmp_path / "s")],
        "reproduce-readme": ["reproduce", "--readme", str(folder), "--runs", str(tmp_path / "s")],
    }[command]
    named = {
        "plot": run / "snapshots.npz",
        "view-run.rrd": tmp_path / "v" / "run.rrd",
        "view-converted": run / "run-converted.rrd",
        "scene": tmp_path / "folder.toml",
        "sweep-spec": tmp_path / "folder.toml",
    }.get(command, folder)
    named.mkdir(parents=True)
    assert main(args) == 2
    _one_error_line(capsys, str(named), "is a directory")
    assert not (tmp_path / "s").exists() and not (tmp_path / "more").exists()
