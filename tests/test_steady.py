"""The one steady-state rule (granflow.analysis.steady) on outflows whose answer is known,
and the analysis of a real run measuring every steady quantity on its window."""

from __future__ import annotations

import numpy as np
import pytest

import granflow
from granflow.analysis.discharge import discharge_rate
from granflow.analysis.report import analyze
from granflow.analysis.steady import (
    BLOCK_S,
    LOW_FRACTION,
    MIN_STEADY_S,
    mser_truncation,
    steady_window,
)
from granflow.record.memory import MemoryRecord


def regular(rate: float, start: float, end: float, rng: np.random.Generator) -> np.ndarray:
    """Discharges at ``rate`` on [start, end), each moved by up to a third of the interval: a
    sub-Poissonian outflow like a hopper's."""
    t = np.arange(start, end, 1.0 / rate)
    return t + rng.uniform(-1.0, 1.0, t.size) / (3.0 * rate)


def test_a_start_up_burst_is_left_out_and_the_steady_rate_found() -> None:
    rng = np.random.default_rng(3)
    # 80 /s for the first 3 s, then 48 /s to 20 s: fig3's start at D = 8 d0
    times = np.concatenate([regular(80.0, 0.0, 3.0, rng), regular(48.0, 3.0, 20.0, rng)])
    state = steady_window(times)
    assert state.steady and state.reason is None
    assert 3.0 <= state.t_start <= 3.0 + 6 * BLOCK_S  # the burst is out: measured 4.0
    assert state.t_end == pytest.approx(times.max())
    fit = discharge_rate(times, state.t_start, state.t_end)
    assert fit.rate == pytest.approx(48.0, rel=0.01)  # measured 48.0
    burst_in = discharge_rate(times)
    assert burst_in.rate > 1.03 * 48.0  # from the first discharge on: 50.0


def test_a_poisson_outflow_after_a_burst_gives_its_rate_within_three_errors() -> None:
    rng = np.random.default_rng(5)
    burst = rng.uniform(0.0, 3.0, rng.poisson(240))
    times = np.sort(np.concatenate([burst, rng.uniform(3.0, 10.0, rng.poisson(336))]))
    state = steady_window(times)
    fit = discharge_rate(times, state.t_start, state.t_end)
    assert state.t_start >= 2.5  # measured 3.02
    assert abs(fit.rate - 48.0) < 3 * fit.stderr  # measured 48.3 +/- 2.6


def test_an_outflow_that_keeps_speeding_up_never_settles() -> None:
    rate = np.linspace(20.0, 100.0, 4000)
    times = np.cumsum(1.0 / rate)
    state = steady_window(times[times < 20.0])
    assert not state.steady
    assert state.window is None and state.t_start is None
    assert "the rate still changes" in state.reason
    assert state.drift > 0.1 and state.drift_sigmas > 3.0
    assert state.to_dict()["status"] == "no steady state"


def test_a_flow_shorter_than_a_steady_window_says_so() -> None:
    state = steady_window(np.linspace(0.1, 0.1 + 0.9 * MIN_STEADY_S, 50))
    assert not state.steady and "the flow lasted" in state.reason
    assert steady_window(np.array([1.0])).reason == "1 discharges: no flow"
    assert steady_window(np.array([])).reason == "0 discharges: no flow"


def test_a_hopper_that_is_not_refilled_is_steady_until_it_runs_low() -> None:
    rng = np.random.default_rng(7)
    times = regular(50.0, 0.0, 20.0, rng)  # 1000 leave: all of the fill
    state = steady_window(times, fill=1000)
    low = np.sort(times)[round((1.0 - LOW_FRACTION) * 1000) - 1]  # the 700th
    assert state.t_end == pytest.approx(low)
    assert steady_window(times).t_end == pytest.approx(times.max())  # refilled: to the end


def test_mser_drops_the_leading_blocks_that_differ_and_at_most_half() -> None:
    assert mser_truncation(np.array([30.0, 20.0, 12.0, 12.0, 11.0, 13.0, 12.0, 12.0])) == 2
    assert mser_truncation(np.full(8, 5.0)) == 0
    assert mser_truncation(np.arange(10.0)) <= 5  # a trend: never past the middle


def test_a_real_run_measures_its_rate_and_its_probe_on_the_one_steady_window() -> None:
    record = MemoryRecord(every=100)
    scene = granflow.load_scene(
        "small_hopper",
        ["scene.steps=24000", "observers.density.top=20", "sources.refill.every=100"],
    )
    granflow.Simulation(scene, observers=[record]).run()
    analysis = analyze(record)
    r, a = analysis.results, analysis.arrays
    events = [e for e in record.events() if e["type"] == "discharged"]
    times = np.array([e["t"] for e in events])
    counts = np.array([len(e["ids"]) for e in events])
    state = steady_window(times, counts)  # refilled: no fill to run low
    assert state.steady
    assert r["steady"] == state.to_dict() and r["steady_window_s"] == state.window
    assert r["discharge_rate"] == discharge_rate(times, state.t_start, state.t_end, counts).rate
    inside = (a["density_t"] >= state.t_start) & (a["density_t"] <= state.t_end)
    assert inside.sum() < len(inside)  # the start-up is left out of the probe too
    assert r["density_probe_mean"] == pytest.approx(np.mean(a["density_probe"][inside]))
    assert r["spectrum_duration_s"] == pytest.approx(
        inside.sum() * np.median(np.diff(a["density_t"]))
    )


def test_a_run_with_no_steady_state_gives_no_rate_and_says_why() -> None:
    record = MemoryRecord(every=1000)
    scene = granflow.load_scene("small_hopper", ["scene.steps=3000"])
    granflow.Simulation(scene, observers=[record]).run()
    r = analyze(record).results
    assert r["steady"]["status"] == "no steady state" and r["steady"]["reason"]
    assert r["discharge_rate"] is None and r["steady_window_s"] is None
    assert "density_probe_mean" not in r
    assert r["spectrum_note"] == f"no steady state: {r['steady']['reason']}"
