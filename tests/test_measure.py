"""The density probe, the clog controller and the analysis report on real small runs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import granflow
from granflow.analysis.report import analyze, write
from granflow.record.memory import MemoryRecord


class EveryStep(granflow.Observer):
    """Keeps the positions of every step."""

    def __init__(self) -> None:
        self.trigger = granflow.Periodic(1)
        self.frames: list[np.ndarray] = []

    def observe(self, simulation: granflow.Simulation) -> None:
        self.frames.append(simulation.state.pos[simulation.state.alive].copy())


def test_density_probe_is_the_100_step_mean_of_box_counts() -> None:
    every = EveryStep()
    scene = granflow.load_scene("small_hopper", ["observers.density.top=20", "scene.steps=6000"])
    sim = granflow.Simulation(scene, observers=[every])
    sim.run()
    probe = next(o for o in sim.observers if type(o).__name__ == "DensityProbe")
    samples = every.frames  # steps 0, 1, 2, ...: the probe's windows are steps 0-99, 100-199, ...
    inside = [
        np.count_nonzero((np.abs(p.real) < 0.78) & (np.abs(p.imag - 6.0) < 0.78)) for p in samples
    ]
    manual = np.array(inside[: len(samples) // 100 * 100]).reshape(-1, 100).mean(axis=1)
    assert len(probe.probe) == len(manual) == 60
    np.testing.assert_allclose(probe.probe, manual, atol=1e-12)
    assert manual.max() > 0.5  # the probe really saw the flow


def test_the_clog_controller_logs_a_clog_in_a_narrow_outlet() -> None:
    record = MemoryRecord(every=1000)
    scene = granflow.load_scene(
        "small_hopper",
        [
            "hopper.outlet=2.2",
            "hopper.height=32",
            "scene.steps=12000",
            "controllers.clogs.quiet=0.3",
        ],
    )
    sim = granflow.Simulation(scene, observers=[record])
    sim.run()
    kinds = [e["type"] for e in record.events()]
    assert "clog_started" in kinds
    (clog,) = sim.controllers
    assert clog.clogs == kinds.count("clog_started") >= 1
    assert kinds.count("clog_ended") in (clog.clogs, clog.clogs - 1)
    assert sim.state.n_alive > 150  # the outlet is blocked: most particles remain


def test_report_from_a_live_record(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    record = MemoryRecord(every=100)
    scene = granflow.load_scene(
        "small_hopper",
        ["scene.steps=24000", "observers.density.top=20", "sources.refill.every=100"],
    )
    sim = granflow.Simulation(scene, observers=[record])
    sim.run()
    summary = sim.finish()
    analysis = analyze(record)
    paths = write(analysis, tmp_path)
    results = json.loads((tmp_path / "analysis.json").read_text())
    for key in (
        "spectrum_slope",
        "spectrum_slope_err",
        "discharge_rate",
        "particles_remaining",
        "stagnant_particles",
    ):
        assert key in results
    assert results["particles_discharged"] == summary["particles_discharged"] > 50
    assert results["axis_flow_speed"] < 0  # the material on the axis moves down
    assert results["particles_remaining"] == summary["particles_remaining"]
    assert 10 < results["discharge_rate"] < 200  # particles/s through a 7 d0 outlet
    assert results["density_source"].startswith("density observer")
    # the waves: the material's speed at each height from the frames, the holes against it
    speed = analysis.arrays["axis_speed"]
    assert speed.shape == analysis.arrays["density_heights"].shape
    assert results["material_speed_median"] < 0
    assert results["axis_speed_source"].startswith("recorded frames")
    assert isinstance(results["holes_count"], int)
    assert len(analysis.arrays["holes_lab_speed"]) == results["holes_count"]
    assert math.isfinite(results["kinematic_speed_median"])
    names = {p.name for p in paths}
    assert {"snapshots.png", "space_time_density.png", "outflow.png", "spectrum.png"} <= names


def test_a_jam_that_never_clears_ends_the_steady_window_of_a_refilled_run() -> None:
    record = MemoryRecord(every=1000)
    scene = granflow.load_scene(
        "small_hopper",
        [
            "hopper.outlet=2.2",
            "hopper.height=32",
            "scene.steps=12000",
            "controllers.clogs.quiet=0.3",
            "sources.refill.every=100",
        ],
    )
    granflow.Simulation(scene, observers=[record]).run()
    events = list(record.events())
    results = analyze(record).results
    last_discharge = max(e["t"] for e in events if e["type"] == "discharged")
    assert events[-1]["type"] != "clog_ended"  # the outlet stays blocked to the end
    assert results["jammed_at_s"] == pytest.approx(last_discharge)
    assert results["flowing_at_end"] is False
    assert results["steady"]["searched_s"][1] == results["jammed_at_s"]  # no steady flow after


def test_a_draining_hopper_is_flowing_until_it_empties() -> None:
    record = MemoryRecord(every=1000)
    scene = granflow.load_scene("small_hopper", ["scene.steps=6000"])
    sim = granflow.Simulation(scene, observers=[record])
    sim.run()
    results = analyze(record).results
    assert sim.state.n_alive > 0
    assert results["flowing_at_end"] is True
    assert results["jammed_at_s"] is None
    assert sim.time - results["last_discharge_s"] <= 0.5


def test_a_jam_ends_the_run_when_asked_and_the_summary_says_why(tmp_path: Path) -> None:
    overrides = [
        "hopper.outlet=2.2",
        "hopper.height=32",
        "scene.steps=40000",
        "controllers.clogs.quiet=0.3",
        "controllers.clogs.stop_after=1.0",
    ]
    record = MemoryRecord(every=1000)
    sim = granflow.Simulation(
        granflow.load_scene("small_hopper", overrides), observers=[record], output_dir=tmp_path
    )
    sim.run()
    stopped_at = sim.step
    sim.run(1000)  # a stopped run advances no further
    assert sim.step == stopped_at
    summary = sim.finish()
    events = list(record.events())
    stop = next(e for e in events if e["type"] == "run_stopped")
    last_discharge = max(e["t"] for e in events if e["type"] == "discharged")
    assert summary["stopped"] == "jammed: no particle has left for 1 s" == stop["reason"]
    assert sim.step < 40000  # ended early
    assert 1.0 <= sim.time - last_discharge <= 1.0 + 100 * sim.dt  # checked every 100 steps


def test_the_averaging_cut_off_follows_the_probe_window() -> None:
    record = MemoryRecord(every=1000)
    scene = granflow.load_scene(
        "small_hopper",
        [
            "scene.steps=24000",
            "observers.density.top=20",
            "observers.density.n_avg=50",
            "sources.refill.every=100",
        ],
    )
    granflow.Simulation(scene, observers=[record]).run()
    results = analyze(record).results
    assert results["spectrum_cutoffs_hz"]["averaging"] == pytest.approx(1 / (50 * scene.dt))
