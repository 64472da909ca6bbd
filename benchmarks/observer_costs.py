"""What a frame, a statistics sample, a checkpoint and a density sample cost, each on its own
and as a share of fig1's step at the default intervals.

    python benchmarks/observer_costs.py                      # at step 40,000, ~2 min
    python benchmarks/observer_costs.py --at 5000 --rounds 9

fig1 runs ``--at`` steps with no observers and is checkpointed; from that state each part is
timed ``--repeat`` times in a row, best of ``--rounds`` (CPU seconds of the process, so that
time spent waiting for a shared machine's cores is left out): the MCAP frame and statistics
sample (``RecordWriter``, the zstd chunks they fill included), the Rerun frame and statistics
sample (``rerun_log``, a batch of ``frames_batch`` frames and one of ``stats_batch`` samples
as the recorder sends them, per frame and per sample; what Rerun's own threads do with them
later is not in these numbers, but is in the side-by-side ones), a checkpoint as the MCAP
recorder writes one (the state, the attachment, the file synced), and the engine's step.
Then the four variants of ``side_by_side`` continue from the checkpoint in lockstep rounds of
200 steps for ``--steps`` steps, which gives the density observer's cost per sample and each
variant's ratio to the engine alone.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from side_by_side import VARIANTS, lockstep, scene

import granflow
from granflow import driver
from granflow.record import capture
from granflow.record import rerun_log as rl
from granflow.record.rates import OutflowRate


def best(fn: Callable[[], object], repeat: int, rounds: int) -> float:
    """Best CPU seconds per call of ``fn`` over ``rounds`` rounds of ``repeat`` calls."""
    times = []
    for _ in range(rounds):
        tick = time.process_time()
        for _ in range(repeat):
            fn()
        times.append((time.process_time() - tick) / repeat)
    return min(times)


def parts(blob: bytes, folder: Path, repeat: int, rounds: int) -> dict[str, float]:
    """Seconds per call of each part, and of one engine step, from the state in ``blob``."""
    observers = {"mcap": {}, "rerun": {}}
    sim = granflow.Simulation.from_checkpoint(
        blob, output_dir=folder, scene=scene("engine", 140_000).with_overrides(observers=observers)
    )
    sim.run(1)  # the recorders open their files
    mcap, rerun = sim.observers
    assert mcap.writer is not None and rerun.rec is not None
    writer, rec, style, rate = mcap.writer, rerun.rec, rerun._style, OutflowRate()
    costs = {
        "MCAP frame": best(lambda: writer.write_frame(capture.frame_of(sim)), repeat, rounds),
        "MCAP statistics sample": best(
            lambda: writer.write_statistics(rate(capture.statistics_of(sim))), repeat, rounds
        ),
        ".rrd frame": best(
            lambda: rl.send_frames(
                rec, [capture.frame_of(sim) for _ in range(rerun.frames_batch)], style
            ),
            repeat,
            rounds,
        )
        / rerun.frames_batch,
        ".rrd statistics sample": best(
            lambda: rl.send_statistics(
                rec, [rate(capture.statistics_of(sim)) for _ in range(rerun.stats_batch)]
            ),
            repeat,
            rounds,
        )
        / rerun.stats_batch,
        "checkpoint": best(lambda: mcap._write_checkpoint(sim, emit=False), 3, rounds),
    }
    sim.finish()
    bare = granflow.Simulation.from_checkpoint(blob, scene=scene("engine", 140_000))
    costs["engine step"] = best(lambda: bare.run(20), 10, rounds) / 20
    return costs


def side_by_side(blob: bytes, folder: Path, steps: int) -> dict[str, dict[str, float]]:
    """The four variants from ``blob`` in lockstep: their ratios to the engine alone."""
    sims = {}
    for variant in VARIANTS:
        chosen = scene(variant, 140_000)
        if variant == "default":
            chosen = driver.with_recorders(chosen)
        (folder / variant).mkdir(parents=True)
        sims[variant] = granflow.Simulation.from_checkpoint(
            blob, output_dir=folder / variant, scene=chosen
        )
        sims[variant].run(1)
    timings = lockstep(sims, steps, 200)
    for sim in sims.values():
        sim.finish()
    ratios = timings.ratios()
    seconds = {k: sum(v) / steps for k, v in timings.cpu.items()}
    for name, ratio in ratios.items():
        ratio["seconds_per_step"] = seconds[name]
    return ratios


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--at", type=int, default=40_000, help="step of the measured state")
    parser.add_argument("--repeat", type=int, default=20, help="calls per timed round")
    parser.add_argument("--rounds", type=int, default=7, help="timed rounds (best kept)")
    parser.add_argument("--steps", type=int, default=10_000, help="steps side by side")
    args = parser.parse_args(argv)
    sim = granflow.Simulation(scene("engine", 140_000))
    sim.run(args.at)
    blob, alive = sim.checkpoint(), sim.state.n_alive
    with tempfile.TemporaryDirectory() as tmp:
        costs = parts(blob, Path(tmp) / "parts", args.repeat, args.rounds)
        ratios = side_by_side(blob, Path(tmp) / "side", args.steps)
    step = costs["engine step"]
    intervals = {"MCAP frame": 100, "MCAP statistics sample": 100, ".rrd frame": 100}
    intervals |= {".rrd statistics sample": 100, "checkpoint": 10_000}
    print(f"fig1 at step {args.at:,}, {alive:,} particles; engine step {step * 1e6:.0f} us (CPU)")
    print("| part | us each | every (steps) | share of the step |")
    print("| --- | --- | --- | --- |")
    for name, every in intervals.items():
        share = costs[name] / (every * step)
        print(f"| {name} | {costs[name] * 1e6:.0f} | {every:,} | {100 * share:.1f} % |")
    share = ratios["density"]["cpu"] - 1.0  # side by side: per sample, all of it included
    density = share * ratios["engine"]["seconds_per_step"]
    print(f"| density sample | {density * 1e6:.1f} | 1 | {100 * share:.1f} % |")
    print()
    print("| variant | CPU ratio | median round | wall ratio |")
    print("| --- | --- | --- | --- |")
    for name, r in ratios.items():
        print(f"| {name} | {r['cpu']:.3f} | {r['cpu_median_round']:.3f} | {r['wall']:.3f} |")


if __name__ == "__main__":
    main()
