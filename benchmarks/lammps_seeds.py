"""granflow and LAMMPS over an ensemble of seeds: the discharge rate of each, and whether
the two ensembles agree.

For each seed the scene is built once, exported before its first step and run by both
codes (``lammps_side_by_side.side_by_side``, LAMMPS deleting fallen particles at the
outlet's own interval). Both count series, sampled every ``--sample-every`` steps, are fitted
the way ``granflow analyze`` fits a run's discharge events: a straight line through the
cumulative outflow between 10 % and 70 % of what left by the end, its error from the
scatter of twenty sub-windows. Prints each seed's rates and, per code, the mean and the
seed standard error; the two means agree when they differ by at most two combined errors.

    python benchmarks/lammps_seeds.py --set 'rotation.inertia="sphere"'   # fig1, seeds 1-8
    python benchmarks/lammps_seeds.py --seeds 1 2 --steps 40000 --json out.json

Each seed's result is written to ``--json`` as it finishes, and a seed already there is not
run again, so an interrupted ensemble can be continued. LAMMPS is not a dependency of
granflow: see ``lammps_side_by_side.py``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from lammps_side_by_side import Result, side_by_side  # noqa: E402

from granflow.analysis.discharge import discharge_rate  # noqa: E402

WINDOW = (0.1, 0.7)  # the share discharged between which the rate is fitted, as analyze's


def outflow_rate(times: list[float], counts: list[int]) -> dict[str, float]:
    """The discharge rate of a sampled count series N(t) in play: each fall of the count is
    a discharge event at its sample's time, fitted between 10 % and 70 % of the total."""
    t = np.asarray(times, float)
    left = np.diff(-np.asarray(counts, float))
    events, sizes = t[1:][left > 0], left[left > 0]
    if sizes.size < 10:
        return {"rate": math.nan, "stderr": math.nan, "t_start": math.nan, "t_end": math.nan}
    total = np.cumsum(sizes)
    lo = events[np.searchsorted(total, WINDOW[0] * total[-1])]
    hi = events[min(np.searchsorted(total, WINDOW[1] * total[-1]), len(total) - 1)]
    fit = discharge_rate(events, lo, hi, sizes)
    return {"rate": fit.rate, "stderr": fit.stderr, "t_start": lo, "t_end": hi}


def one_seed(args: argparse.Namespace, seed: int) -> dict[str, Any]:
    """Both codes on ``seed``: each code's rate, particles left and wall time."""
    overrides = [*args.overrides, f"scene.seed={seed}"]
    meta, results = side_by_side(
        args.scene,
        args.steps,
        args.sample_every,
        [None],
        out_dir=args.out / f"seed_{seed}" if args.out else None,
        overrides=overrides,
        log=lambda msg: print(f"seed {seed}: {msg}", file=sys.stderr, flush=True),
    )
    row: dict[str, Any] = {"seed": seed, "steps": meta["steps"], "dt": meta["dt"]}
    for name, r in zip(("granflow", "lammps"), results, strict=True):
        row[name] = _code(r)
    return row


def _code(r: Result) -> dict[str, Any]:
    return {
        **outflow_rate(r.times, r.counts),
        "left": r.particles_left,
        "wall_time_s": r.wall_time_s,
        "last_count_t": r.times[-1] if r.times else math.nan,
    }


def summary(rows: list[dict[str, Any]]) -> str:
    """Per-seed rates, each code's mean +- seed standard error, the paired difference and
    the verdict (agree: the means differ by at most two combined errors)."""
    lines = [f"{'seed':>4s} {'granflow [1/s]':>16s} {'LAMMPS [1/s]':>16s}  windows [s]"]
    for row in rows:
        g, m = row["granflow"], row["lammps"]
        lines.append(
            f"{row['seed']:4d} {g['rate']:8.2f} +- {g['stderr']:4.2f} "
            f"{m['rate']:8.2f} +- {m['stderr']:4.2f}  [{g['t_start']:.1f}, {g['t_end']:.1f}] "
            f"[{m['t_start']:.1f}, {m['t_end']:.1f}]"
        )
    g = np.array([row["granflow"]["rate"] for row in rows])
    m = np.array([row["lammps"]["rate"] for row in rows])
    n = len(rows)
    if n < 2:
        return "\n".join(lines)
    se_g, se_m = g.std(ddof=1) / math.sqrt(n), m.std(ddof=1) / math.sqrt(n)
    combined = math.hypot(se_g, se_m)
    diff = g - m
    lines += [
        f"mean granflow {g.mean():.1f} +- {se_g:.1f} (seed std {g.std(ddof=1):.1f}), "
        f"LAMMPS {m.mean():.1f} +- {se_m:.1f} (seed std {m.std(ddof=1):.1f}) over {n} seeds",
        f"difference {g.mean() - m.mean():+.1f} /s = "
        f"{abs(g.mean() - m.mean()) / combined:.2f} combined errors "
        f"({'agree' if abs(g.mean() - m.mean()) <= 2 * combined else 'DISAGREE'}); paired "
        f"{diff.mean():+.1f} +- {diff.std(ddof=1) / math.sqrt(n):.1f}",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line: run the seeds not yet in ``--json`` and print the summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="fig1", help="built-in name or TOML path")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 9)))
    parser.add_argument("--steps", type=int, help="steps (default: the scene's)")
    parser.add_argument("--sample-every", type=int, default=100, help="count sampling")
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument("--out", type=Path, help="folder for the LAMMPS files")
    parser.add_argument("--json", type=Path, help="the per-seed results, read and extended")
    args = parser.parse_args(argv)
    done: list[dict[str, Any]] = []
    if args.json is not None and args.json.exists():
        done = json.loads(args.json.read_text())["seeds"]
    for seed in args.seeds:
        if any(row["seed"] == seed for row in done):
            continue
        done.append(one_seed(args, seed))
        if args.json is not None:
            record = {"scene": args.scene, "overrides": args.overrides, "seeds": done}
            args.json.write_text(json.dumps(record, indent=2))
    print(summary([row for row in done if row["seed"] in args.seeds]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
