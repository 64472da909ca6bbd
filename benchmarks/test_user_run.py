"""What observing and recording cost on top of the engine: the run a user starts against the
engine alone.

    pytest benchmarks/test_user_run.py --benchmark-only      # ~5-10 min
    pytest benchmarks/test_user_run.py --bench-size tiny     # smoke run

Four cases, run one after the other in one session, so that their ratios are meaningful:
the fig1 scene with no observers (the engine alone), with its density observer only, with
the two recorders only (MCAP and .rrd at their default intervals), and as ``granflow run
fig1 --out DIR`` runs it (density, snapshots and both recorders, files written). Each runs
the whole scene once (2,000 steps at ``--bench-size tiny``).

A machine shared with other work times the four cases under different loads, so
``test_ratios`` measures the ratios themselves: the four variants run the whole scene side
by side in one process, in alternating rounds of 200 steps (``side_by_side``), and
``extra_info`` holds each one's wall and CPU seconds and its ratios to the engine alone.
What they gave is in the README's Speed section. Nothing is asserted about a time.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from side_by_side import VARIANTS, Timings, build, lockstep


def whole_run(variant: str, steps: int, folder: Path) -> dict[str, Any]:
    sim = build(variant, steps, folder)
    sim.run()
    return sim.finish()


@pytest.mark.parametrize("variant", VARIANTS)
def test_fig1_observed(benchmark: Any, tiny: bool, tmp_path: Path, variant: str) -> None:
    steps = 2_000 if tiny else 140_000
    summary = benchmark.pedantic(whole_run, args=(variant, steps, tmp_path), rounds=1, iterations=1)
    benchmark.extra_info.update(
        variant=variant, steps=steps, particle_steps_per_s=summary["particle_steps_per_s"]
    )
    assert summary["steps"] == steps
    written = {p.name for p in tmp_path.iterdir()}
    if variant in ("recording", "default"):
        assert {"run.mcap", "run.rrd"} <= written
    if variant in ("density", "default"):
        assert "density.npz" in written


def test_ratios(benchmark: Any, tiny: bool, tmp_path: Path) -> None:
    """The four variants side by side over the whole run, in alternating rounds: seconds
    each and the ratios of each to the engine alone."""
    steps, chunk = (2_000, 200) if tiny else (140_000, 200)
    sims = {variant: build(variant, steps, tmp_path / variant) for variant in VARIANTS}
    timed: Callable[[], Timings] = lambda: lockstep(sims, steps, chunk)  # noqa: E731
    timings = benchmark.pedantic(timed, rounds=1, iterations=1)
    for sim in sims.values():
        sim.finish()
    benchmark.extra_info.update(
        steps=steps,
        chunk=chunk,
        wall_seconds={k: sum(v) for k, v in timings.wall.items()},
        cpu_seconds={k: sum(v) for k, v in timings.cpu.items()},
        ratio_to_engine=timings.ratios(),
    )
    assert all(math.isfinite(sum(v)) and sum(v) > 0 for v in timings.wall.values())
    states = {sim.state_sha256() for sim in sims.values()}
    assert len(states) == 1  # observing changes nothing of the run
