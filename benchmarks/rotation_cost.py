"""What rotation costs a step: fig1 without and with ``[rotation]`` (and with a rolling
resistance), in one process, measured in turns.

Each variant is advanced to the same step first (``--warm``, by default 20,000: the hopper
packed and draining), then the variants take turns at ``--chunk`` steps each, ``--turns``
times, so that a machine shared with other work slows them alike; the best turn of each is
its speed, in particle-steps per second (the variants drain apart, so steps per second would
compare different counts). No observers.

    python benchmarks/rotation_cost.py                 # fig1, 20,000 steps in, 7 turns
    python benchmarks/rotation_cost.py --turns 11 --chunk 2000
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import granflow  # noqa: E402 - after the thread settings

VARIANTS = {
    "off": {},
    "rotation": {"rotation": {}},
    "rotation + rolling": {"rotation": {}, "forces.rolling_resistance": {"mu_r": 0.05}},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="fig1")
    parser.add_argument("--warm", type=int, default=20_000)
    parser.add_argument("--chunk", type=int, default=1_000)
    parser.add_argument("--turns", type=int, default=7)
    args = parser.parse_args()
    base = granflow.load_scene(args.scene).with_overrides(observers={})
    sims = {}
    for name, overrides in VARIANTS.items():
        sim = granflow.Simulation(base.with_overrides(**overrides))
        sim.run(args.warm)
        sims[name] = sim
    best = dict.fromkeys(sims, 0.0)
    for _ in range(args.turns):
        for name, sim in sims.items():
            n = sim.state.n_alive
            start = time.perf_counter()
            sim.run(args.chunk)
            rate = n * args.chunk / (time.perf_counter() - start)
            best[name] = max(best[name], rate)
    for name, rate in best.items():
        n = sims[name].state.n_alive
        print(
            f"{name:>20}: {rate / 1e6:.2f} M particle-steps/s (best of {args.turns}), "
            f"x{best['off'] / rate:.2f} the time of off; {n} particles left"
        )


if __name__ == "__main__":
    main()
