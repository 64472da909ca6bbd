"""The skin ``granflow tune`` chooses for the benchmark scenes, its speed-up over the
default 0.2 d0 and the share of the step the rebuilds take at each.

    python benchmarks/skin_tuning.py                          # fig1, fig1_10k, pile_100k
    python benchmarks/skin_tuning.py --scene fig1_10k --steps 300 --rounds 3
    python benchmarks/skin_tuning.py --clock cpu             # on a machine shared with others
    python benchmarks/skin_tuning.py --scene fig1 --whole 0.2,0.4 --clock cpu  # whole runs

Each scene is tuned as ``granflow tune`` tunes it (``granflow.tune.tune``: the state after
the default warm-up, every skin timed from it in alternating rounds, the best of each kept),
with a measure that also times the neighbour-list rebuilds inside the timed steps, so the
rebuild share is that of the same steps the table's time comes from.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import granflow
from granflow import tune

ROUNDS = {"pile_100k": 2}
STEPS = {"pile_100k": 200}


def measured(
    name: str, steps: int | None, rounds: int | None, clock: Callable[[], float]
) -> list[dict[str, Any]]:
    """Rows per skin of the tuning of the built-in ``name`` timed by ``clock``: the table's
    numbers and the rebuilds' share of the best round's time."""
    seen: dict[float, list[tuple[float, float]]] = {}

    def measure(sim: granflow.Simulation, n: int) -> float:
        nl = sim.engine.neighbours
        inner, spent = nl.rebuild, [0.0]

        def rebuild(*args: Any) -> None:
            tick = clock()
            inner(*args)
            spent[0] += clock() - tick

        nl.rebuild = rebuild  # type: ignore[method-assign]  # this copy only
        tick = clock()
        sim.run(n)
        seconds = clock() - tick
        seen.setdefault(nl.skin, []).append((seconds, spent[0]))
        return seconds

    scene = granflow.load_scene(name)
    result = tune.tune(
        scene,
        steps=steps or STEPS.get(name, tune.STEPS),
        rounds=rounds or ROUNDS.get(name, tune.ROUNDS),
        measure=measure,
    )
    rows = []
    for t in result.trials:
        seconds, rebuilding = min(seen[t.skin])
        rows.append(
            {
                "scene": name,
                "skin": t.skin,
                "best": t is result.best,
                "baseline": t.skin == result.baseline,
                "rebuild every": t.rebuild_interval,
                "pairs per particle": t.pairs_per_particle,
                "us per step": t.us_per_step,
                "M particle-steps/s": t.particle_steps_per_s / 1e6,
                "rebuild share": rebuilding / seconds,
                "speedup": result.speedup,
                "warmup": result.warmup,
                "particles": t.particles,
            }
        )
    return rows


def whole_runs(
    name: str, skins: list[float], rounds: int, clock: Callable[[], float], steps: int | None
) -> dict[float, float]:
    """The best time of a whole run of the built-in ``name`` (observers left out; ``steps``
    of it, or all) at each of ``skins``, the skins alternating within each round."""
    best: dict[float, float] = {}
    for r in range(rounds):
        for skin in skins if r % 2 == 0 else skins[::-1]:
            overrides = [f"neighbours.skin={skin}"] + ([f"scene.steps={steps}"] if steps else [])
            scene = granflow.load_scene(name, overrides).with_overrides(observers={})
            sim = granflow.Simulation(scene)
            tick = clock()
            sim.run()
            best[skin] = min(best.get(skin, float("inf")), clock() - tick)
    return best


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", action="append", help="built-in scene (repeatable)")
    parser.add_argument("--steps", type=int, help="steps per skin and round")
    parser.add_argument("--rounds", type=int, help="alternating rounds")
    parser.add_argument(
        "--clock",
        choices=["wall", "cpu"],
        default="wall",
        help="wall clock (what granflow tune uses) or the process's CPU time, which a "
        "machine shared with other jobs does not inflate with the time it runs them",
    )
    parser.add_argument(
        "--whole",
        metavar="S1,S2",
        help="instead: whole runs at these skins, alternating, best of --rounds (default 2)",
    )
    parser.add_argument("--run-steps", type=int, help="with --whole: steps of each run")
    args = parser.parse_args(argv)
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    if args.whole:
        skins = [float(s) for s in args.whole.split(",")]
        for name in args.scene or ["fig1"]:
            best = whole_runs(name, skins, args.rounds or 2, clock, args.run_steps)
            base = best[skins[0]]
            for skin, seconds in best.items():
                print(f"{name} skin {skin:g}: {seconds:.2f} s ({base / seconds:.3f}x)", flush=True)
        return
    print(
        "| scene | skin | rebuild every (steps) | pairs / particle | us / step | "
        "M particle-steps/s | rebuild share |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name in args.scene or ["fig1", "fig1_10k", "pile_100k"]:
        rows = measured(name, args.steps, args.rounds, clock)
        for r in rows:
            mark = " (best)" if r["best"] else " (default)" if r["baseline"] else ""
            print(
                f"| {name} | {r['skin']:g}{mark} | {r['rebuild every']:.1f} | "
                f"{r['pairs per particle']:.2f} | {r['us per step']:.1f} | "
                f"{r['M particle-steps/s']:.2f} | {100 * r['rebuild share']:.0f} % |",
                flush=True,
            )
        first = rows[0]
        print(
            f"<!-- {name}: {first['particles']:.0f} particles from step {first['warmup']}; "
            f"best over default {first['speedup']:.3f}x -->",
            flush=True,
        )


if __name__ == "__main__":
    main()
