"""The skin chosen by measurement (``granflow.tune``, ``granflow tune``, ``skin = "auto"``):
on a stubbed clock a known cost curve gives its known minimum; the written scene is the
input with that skin; an "auto" run holds the number it chose, and a resume and a rerun with
that number give its bits; bad ladders are one line and exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import granflow
from granflow import tune
from granflow.cli import main
from granflow.plugins import default_manager
from granflow.scene import Scene
from granflow.system import System


def cost(skin: float) -> float:
    """A time per step with its minimum at a skin of 0.4 (seconds)."""
    return 1e-4 * (1.0 + (skin - 0.4) ** 2)


@pytest.fixture
def measured(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """The wall clock replaced by ``cost``: the skins measured, in order."""
    skins: list[float] = []

    def stub(sim: granflow.Simulation, steps: int) -> float:
        skins.append(sim.engine.neighbours.skin)
        sim.run(steps)
        return cost(sim.engine.neighbours.skin) * steps

    monkeypatch.setattr(tune, "timed", stub)
    return skins


def test_the_known_cost_curve_gives_its_minimum(measured: list[float]) -> None:
    scene = granflow.load_scene("small_hopper")
    result = tune.tune(scene, [0.1, 0.3, 0.4, 0.6], steps=20, rounds=3, warmup=300)
    assert result.best.skin == 0.4
    assert result.baseline == 0.2  # the scene's own skin, measured beside the ladder
    assert [t.skin for t in result.trials] == [0.1, 0.2, 0.3, 0.4, 0.6]
    forwards = [0.1, 0.2, 0.3, 0.4, 0.6]
    assert measured == forwards + forwards[::-1] + forwards  # alternating rounds
    assert result.speedup == pytest.approx(cost(0.2) / cost(0.4))
    wide = next(t for t in result.trials if t.skin == 0.6)
    narrow = result.trials[0]
    assert wide.pairs_per_particle > narrow.pairs_per_particle  # a wider skin lists more
    assert wide.rebuilds <= narrow.rebuilds


def test_the_warmup_is_a_free_fall_over_the_particles_height() -> None:
    scene = granflow.load_scene("fig1")  # dt = 2e-4, g = 10, 140,000 steps
    assert tune.warmup_steps(scene, 150.0, 0.0) == 27_387  # sqrt(2 * 150 / 10) / dt
    assert tune.warmup_steps(scene, 1e6, 0.0) == 70_000  # at most half the run
    assert tune.warmup_steps(granflow.load_scene("two_discs"), 5.0, 0.0) == 0  # no gravity


def test_tune_writes_the_scene_with_the_best_skin(measured: list[float], tmp_path: Path) -> None:
    out = tmp_path / "tuned.toml"
    args = ["tune", "small_hopper", "--skins", "0.3,0.4", "--steps", "10", "--rounds", "1"]
    assert main([*args, "--warmup", "100", "--write", str(out)]) == 0
    written = Scene.load(out)
    assert written == granflow.load_scene("small_hopper", ["neighbours.skin=0.4"])
    assert "0.4 (" in out.read_text().splitlines()[0]  # a comment says where it came from
    assert main([*args, "--warmup", "100", "--write", str(out)]) == 2  # never replaced unasked
    assert main([*args, "--warmup", "100", "--write", str(out), "--force"]) == 0
    assert main(["tune", str(out), "--steps", "5", "--write", str(out), "--force"]) == 2


@pytest.mark.parametrize(
    ("skins", "message"),
    [
        ("-0.1", "--skins = -0.1: each skin must be a real in (0, 10]"),
        ("0.2,-1", "--skins = -1.0: each skin must be a real in (0, 10]"),
        ("", "--skins = '': is empty: give at least one skin"),
        ("0.2,wide", "--skins = 'wide': must be a number (a length)"),
    ],
)
def test_a_bad_ladder_is_one_line_and_exit_2(
    skins: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["tune", "small_hopper", "--skins", skins]) == 2
    err = capsys.readouterr().err
    assert err == f"granflow: error: {message}\n"


@pytest.mark.parametrize("value", ["-0.1", "0", "automatic"])
def test_a_bad_skin_in_a_scene_is_one_line_and_exit_2(
    value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert (
        main(["run", "small_hopper", "--set", f"neighbours.skin={value}", "--out", str(out)]) == 2
    )
    (line,) = capsys.readouterr().err.splitlines()
    shown = value if value != "automatic" else repr(value)
    assert line.startswith(f"granflow: error: neighbours.skin = {shown}: must be")
    assert line.endswith("(or be 'auto')")
    assert not out.exists()


def test_auto_is_recorded_and_a_resume_and_a_rerun_keep_its_bits(
    measured: list[float], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first, resumed, rerun = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    auto = ["run", "small_hopper", "--set", "neighbours.skin=auto", "--steps", "2000"]
    assert main([*auto, "--out", str(first)]) == 0
    assert capsys.readouterr().out.startswith('neighbours.skin = "auto": 0.4, ')
    summary = json.loads((first / "summary.json").read_text())
    chosen = summary["neighbour_skin"]
    assert chosen == 0.4 == summary["skin_tuning"]["skin"]  # the stubbed curve's minimum
    assert summary["skin_tuning"]["baseline"] == 0.2
    assert summary["steps"] == 2000  # the tuning is off the run's steps
    tuned = len(measured)
    record = ["run", "--resume", str(first / "run.mcap"), "--steps", "2000"]
    assert main([*record, "--out", str(resumed)]) == 0
    assert len(measured) == tuned  # the resume tunes nothing: it has the record's skin
    again = json.loads((resumed / "summary.json").read_text())
    assert again["neighbour_skin"] == chosen and "skin_tuning" not in again
    fixed = ["run", "small_hopper", "--set", f"neighbours.skin={chosen}", "--steps", "4000"]
    assert main([*fixed, "--no-record", "--out", str(rerun)]) == 0
    straight = json.loads((rerun / "summary.json").read_text())
    assert again["state_sha256"] == straight["state_sha256"]


def test_auto_tunes_off_the_runs_random_stream(measured: list[float]) -> None:
    scene = granflow.load_scene("small_hopper", ["scene.steps=500"])
    auto = granflow.Simulation(scene.with_overrides(**{"neighbours.skin": "auto"}))
    assert auto.scene == scene.with_overrides(**{"neighbours.skin": 0.4})
    fixed = granflow.Simulation(scene.with_overrides(**{"neighbours.skin": 0.4}))
    auto.run()
    fixed.run()
    assert auto.state_sha256() == fixed.state_sha256()


def test_the_default_skin_stays_fixed() -> None:
    scene = granflow.load_scene("fig1")
    assert scene.table("neighbours")["skin"] == 0.2
    assert granflow.load_scene("fig1", ["particles.diameter=2"]).table("neighbours")["skin"] == 0.4


@pytest.mark.parametrize(
    ("option", "value"), [("--steps", "0"), ("--rounds", "0"), ("--warmup", "-5")]
)
def test_a_bad_budget_is_one_line_and_exit_2(
    option: str, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["tune", "small_hopper", option, value]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"granflow: error: {option} = {value}: must be >= ")


def test_an_auto_skin_is_not_exported_nor_run_on_a_system_built_by_hand(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "lammps"
    auto = ["export", "lammps", "small_hopper", "--set", "neighbours.skin=auto"]
    assert main([*auto, "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith("granflow: error: neighbours.skin = 'auto': ")
    assert not out.exists()
    scene = granflow.load_scene("small_hopper", ["neighbours.skin=auto"])
    with pytest.raises(granflow.SceneError, match="neighbours.skin = 'auto'"):
        granflow.Simulation.from_system(System.build(scene, default_manager()))


def test_the_cpu_clock_times_the_steps(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["tune", "small_hopper", "--skins", "0.3", "--steps", "20", "--rounds", "1"]
    assert main([*args, "--warmup", "50", "--clock", "cpu"]) == 0
    out = capsys.readouterr().out
    assert "by the cpu clock" in out.splitlines()[0]
    sim = granflow.Simulation(granflow.load_scene("small_hopper"))
    sim.run(1)
    assert tune.cpu_timed(sim, 50) > 0 and sim.step == 51
