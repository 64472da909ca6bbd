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


def test_force_clears_only_a_runs_own_files(tmp_path: Path) -> None:
    (tmp_path / "thesis.tex").write_text("years of work")
    for seed in ("1", "2"):
        args = ["run", *TINY, "--seed", seed, "--out", str(tmp_path), "--force"]
        assert main(args) == 0
    assert (tmp_path / "thesis.tex").read_text() == "years of work"
    assert json.loads((tmp_path / "summary.json").read_text())["seed"] == 2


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
    """The suggestion is the largest dt that keeps 10 steps per collision and a 20 % margin
    below the limit; the message says both (before, it was t_c / 50, 13 times below)."""
    assert main(["run", *TINY, "--no-record", "--dt", "2e-3", "--out", str(tmp_path / "r")]) == 3
    line = _one_error_line(capsys, "try dt <=", "steps per collision at impact speed", "margin")
    suggested = float(line.split("try dt <=")[1].split()[0])
    limit = float(line.split("stable limit")[1].split()[0])
    assert 0.3 * limit <= suggested <= 0.8 * limit


def test_an_impossible_fill_is_refused_at_once(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "fig1", "--set", "particles.count=100000", "--no-record"]) == 2
    _one_error_line(capsys, "particles.count = 100000", "area")


def test_reproduce_quick_never_writes_docs_results(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--quick", "--only", "fig1", "--workers", "1"]) == 0
    assert not (tmp_path / "docs").exists()
    results = tmp_path / "runs" / "reproduce-quick" / "results"
    assert json.loads((results / "results.json").read_text())["mode"] == "quick"
    assert (results / "results.md").read_text().startswith("Mode: **quick**")


def test_a_law_the_preflight_cannot_see_is_warned_about() -> None:
    import warnings

    import granflow

    class Glue(granflow.ForceLaw):
        def add_forces(self, contacts: granflow.ContactBatch) -> None:
            contacts.fn -= contacts.touch

    class GluePlugin:
        @granflow.hookimpl
        def granflow_force_laws(self) -> dict:
            return {"glue": Glue}

    plugins = granflow.PluginManager()
    plugins.register(GluePlugin())
    scene = granflow.load_scene("two_discs", ["forces.glue={}"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        granflow.Simulation(scene, plugins=plugins).start()
    assert any("cannot see Glue" in str(w.message) for w in caught)


def test_plugins_name_lists_each_parameter(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plugins", "normal_dashpot"]) == 0
    out = capsys.readouterr().out
    assert "normal_dashpot (force_law: granflow_builtins.forces.NormalDashpot)" in out
    assert "  gamma [1/s]: real >= 0, required." in out
    assert "  clip: boolean (true or false), default False." in out
    assert main(["plugins", "mcap"]) == 0
    assert capsys.readouterr().out.count("frames_every") == 1  # an observer and a recorder
    assert main(["plugins", "nope"]) == 2
    _one_error_line(capsys, "'nope'", "hertz")


def test_analyze_says_when_the_density_is_not_the_observers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A record without the density observer: a warning on stderr and in the JSON, and no
    spectrum slope from frames; with the observer, neither."""
    for observer, warned in ((False, True), (True, False)):
        out = tmp_path / f"run{observer}"
        extra = ["--set", "observers.density={}"] if observer else []
        assert main(["run", *TINY, "--steps", "300", *extra, "--out", str(out)]) == 0
        capsys.readouterr()
        assert main(["analyze", str(out / "run.mcap")]) == 0
        err = capsys.readouterr().err
        results = json.loads((out / "analysis" / "analysis.json").read_text())
        assert ("no density observer" in err) is warned
        assert ("measurement_warning" in results) is warned
        if warned:
            assert results["spectrum_slope"] is None
