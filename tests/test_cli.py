"""The command line: exit codes, summary.json, and nothing written on bad input."""

from __future__ import annotations

import inspect
import json
import subprocess
import sys
from pathlib import Path

import pytest

from granflow.cli import COMMANDS, main

SUMMARY_KEYS = {
    "scene",
    "steps",
    "dt",
    "simulated_time",
    "wall_time_s",
    "particle_steps_per_s",
    "particles_remaining",
    "particles_discharged",
    "max_overlap_ratio",
    "state_sha256",
}


def test_run_writes_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    code = main(["run", "small_hopper", "--steps", "300", "--out", str(out), "--seed", "3"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["steps"] == 300 and summary["seed"] == 3
    assert summary["simulated_time"] == pytest.approx(300 * 2e-4)
    assert summary["particles_remaining"] + summary["particles_discharged"] == 200
    assert "small_hopper" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["no_such_scene"], "no_such_scene"),
        (["small_hopper", "--dt", "0"], "scene.dt"),
        (["small_hopper", "--steps", "-5"], "scene.steps"),
        (["small_hopper", "--set", "hopper.theta=190"], "hopper.theta"),
        (["small_hopper", "--set", "hopper.outlet=0.2"], "hopper.outlet"),
        (["small_hopper", "--set", "forces.cundall.mu=-1"], "forces.cundall.mu"),
        (["small_hopper", "--set", 'integrator.name="rk4"'], "integrator"),
        (["small_hopper", "--set", "forces.magic.x=1"], "forces.magic"),
    ],
)
def test_bad_input_exits_2_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], field: str
) -> None:
    out = tmp_path / "run"
    assert main(["run", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]
    assert not out.exists()


def test_toml_error_exits_2_with_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = tmp_path / "bad.toml"
    scene.write_text("[scene]\ndt = 1e-4\n steps = [\n")
    assert main(["run", str(scene), "--out", str(tmp_path / "o")]) == 2
    assert "line" in capsys.readouterr().err


def test_clearly_unstable_dt_exits_3(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["run", "small_hopper", "--dt", "0.01", "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert "step 0" in err and "try dt <=" in err
    assert not out.exists()


def test_instability_during_run_exits_3(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["run", "small_hopper", "--out", str(tmp_path / "r"), "--dt", "3e-3"]
    args += ["--set", "stability.preflight='off'"]
    assert main(args) == 3
    err = capsys.readouterr().err
    assert "unstable at step" in err and "try dt <=" in err


def test_contacts_too_soft_for_the_load_are_not_blamed_on_dt(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Y = 20 lets the pile sink into itself past stability.max_overlap without gaining
    energy: a smaller dt would not help, so none is suggested."""
    args = ["run", "small_hopper", "--out", str(tmp_path / "r"), "--set", "forces.hertz.Y=20"]
    assert main(args) == 3
    err = capsys.readouterr().err
    assert "overlap reached" in err and "too soft" in err and "try dt" not in err, err


def test_scenes_and_plugins_listing(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenes"]) == 0
    assert "fig1" in capsys.readouterr().out
    assert main(["plugins"]) == 0
    listing = capsys.readouterr().out
    for name in ("hertz", "cundall", "particle_wall", "gear5", "refill", "snapshots"):
        assert name in listing


def test_console_script_is_installed_and_quiet_in_a_pipe(tmp_path: Path) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "granflow.cli",
            "run",
            "small_hopper",
            "--steps",
            "200",
            "--out",
            str(tmp_path / "r"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "\r" not in result.stderr  # no progress bar when not on a terminal


def test_export_lammps(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "lmp"
    assert main(["export", "lammps", "small_hopper", "--out", str(out), "--steps", "500"]) == 0
    script = (out / "small_hopper.in").read_text()
    assert "pair_style granular" in script and "run 500" in script
    assert (out / "small_hopper.data").is_file()
    assert main(["export", "lammps", "slope", "--out", str(tmp_path / "no")]) == 2
    assert "line_wall" in capsys.readouterr().err


def test_run_records_resumes_and_analyses(tmp_path: Path) -> None:
    first, second, straight = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    assert main(["run", "small_hopper", "--steps", "4000", "--out", str(first)]) == 0
    assert (first / "run.mcap").is_file() and (first / "run.rrd").is_file()
    assert (
        main(["run", "--resume", str(first / "run.mcap"), "--steps", "4000", "--out", str(second)])
        == 0
    )
    assert (
        main(["run", "small_hopper", "--steps", "8000", "--out", str(straight), "--no-record"]) == 0
    )
    assert not (straight / "run.mcap").exists()
    resumed = json.loads((second / "summary.json").read_text())
    expected = json.loads((straight / "summary.json").read_text())
    assert resumed["steps"] == 8000
    assert resumed["state_sha256"] == expected["state_sha256"]

    assert main(["analyze", str(second / "run.mcap"), "--out", str(tmp_path / "an")]) == 0
    analysis = json.loads((tmp_path / "an" / "analysis.json").read_text())
    assert analysis["particles_remaining"] == expected["particles_remaining"]
    assert main(["rerun", str(first / "run.mcap"), "--out", str(tmp_path / "x.rrd")]) == 0
    assert (tmp_path / "x.rrd").stat().st_size > 0


def test_resume_refuses_its_own_folder_and_missing_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "a"
    assert main(["run", "small_hopper", "--steps", "200", "--out", str(run)]) == 0
    assert main(["run", "--resume", str(run / "run.mcap"), "--out", str(run)]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["run", "--resume", str(run / "run.mcap"), "--steps", "100"]) == 0
    resumed = json.loads((tmp_path / "a-resumed" / "summary.json").read_text())
    assert resumed["steps"] == 300
    assert main(["run", "--resume", str(tmp_path / "none.mcap"), "--out", str(tmp_path)]) == 2
    assert main(["analyze", str(tmp_path / "none.mcap")]) == 2


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_module_adds_its_options_and_handles_itself(name: str) -> None:
    """What granflow.cli.CommandModule promises of each command's module."""
    module = COMMANDS[name].load()
    options = inspect.signature(module.add_arguments)
    handle = inspect.signature(module.handle)
    assert list(options.parameters) == ["parser"] and options.return_annotation == "None"
    assert list(handle.parameters) == ["args"] and handle.return_annotation == "int"
