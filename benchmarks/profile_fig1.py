"""Where the time goes in the fig1 scene: manual timers around each stage of the step.

    python benchmarks/profile_fig1.py --steps 40000 [--markdown]

Each stage's method is wrapped (on the class or the instance) with a perf_counter
accumulator; nested stages are reported exclusive of the stages inside them. A wrapped call
costs about 0.2 us, a few per step against ~150 us per step, so the timers move the total
by about 1 %. The stages:

- neighbour search: the cKDTree pair query and wall-grid look-up of a rebuild;
- pair list set-up: per-pair constants, pair keys and their sort at a rebuild;
- history carry: moving per-contact history to the new list (searchsorted on keys);
- incidence matrix: the sparse gather/scatter matrix built at a rebuild;
- rebuild check / compaction: the "moved more than half the skin" test, dropping the dead;
- contact geometry: normals, overlaps, relative velocities, masks (every step);
- one line per force law: its ``add_forces``;
- friction switches and scatter: ``apply_laws`` less its laws, and the sparse matvec onto
  particles;
- integration: the integrator's two half steps;
- sources, observers, checks: the outlet, snapshots and the stability check;
- force assembly: summing the groups, a = F / m + g;
- loop and bookkeeping: what is left of the step loop.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import granflow
from granflow import contacts

TIMES: dict[str, float] = defaultdict(float)
CALLS: dict[str, int] = defaultdict(int)
_STACK: list[list[float]] = []


def timed(label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` with its time added to TIMES[label], exclusive of nested timed calls."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        _STACK.append([0.0])
        tick = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            elapsed = time.perf_counter() - tick
            inner = _STACK.pop()[0]
            TIMES[label] += elapsed - inner
            CALLS[label] += 1
            if _STACK:
                _STACK[-1][0] += elapsed

    return wrapper


def instrument(sim: granflow.Simulation) -> None:
    """Wrap the stages of ``sim``'s step (class methods of the contact groups, instance
    methods of the rest)."""
    for cls, name, label in (
        (contacts.PairContacts, "rebuild", "neighbour search"),
        (contacts.LineContacts, "rebuild", "neighbour search"),
        (contacts.PairContacts, "set_list", "pair list set-up"),
        (contacts.LineContacts, "set_list", "pair list set-up"),
        (contacts.ContactBatch, "_carry_history", "history carry"),
        (contacts.ContactBatch, "_adopt", "incidence matrix"),
        (contacts.PairContacts, "update", "contact geometry"),
        (contacts.LineContacts, "update", "contact geometry"),
        (contacts.ContactBatch, "apply_laws", "friction switches and scatter"),
        (contacts.ContactBatch, "forces_on_particles", "friction switches and scatter"),
    ):
        setattr(cls, name, timed(label, getattr(cls, name)))
    run = sim._run  # the run that drives the engine
    for owner, name, label in (
        (run.checks, "check", "sources, observers, checks"),
        (sim.engine, "advance", "loop and bookkeeping"),
        (run, "_service", "sources, observers, checks"),
        (sim.engine, "_compute_forces", "force assembly (sum, F / m + g)"),
    ):
        setattr(owner, name, timed(label, getattr(owner, name)))
    for name in ("needs_rebuild", "rebuild"):
        setattr(
            sim.engine.neighbours,
            name,
            timed("rebuild check / compaction", getattr(sim.engine.neighbours, name)),
        )
    sim.state.compact = timed("rebuild check / compaction", sim.state.compact)
    for law in sim.engine.force_laws:
        law.add_forces = timed(f"force law: {type(law).__name__}", law.add_forces)
    integ = sim.engine.integrator
    integ.before_forces = timed("integration", integ.before_forces)
    integ.after_forces = timed("integration", integ.after_forces)


def profile(steps: int, overrides: list[str]) -> tuple[dict[str, Any], float]:
    """Run fig1 for ``steps`` with timers; returns (summary, wall seconds of the run)."""
    sim = granflow.Simulation(granflow.load_scene("fig1", [f"scene.steps={steps}", *overrides]))
    instrument(sim)
    tick = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - tick
    return sim.finish(), wall


def table(summary: dict[str, Any], wall: float) -> str:
    """The profile as a markdown table, largest stage first."""
    total = sum(TIMES.values())
    steps = summary["steps"]
    lines = [
        "| stage | share | µs per step | calls per step |",
        "| --- | --- | --- | --- |",
    ]
    for label, seconds in sorted(TIMES.items(), key=lambda kv: -kv[1]):
        lines.append(
            f"| {label} | {seconds / total:.1%} | {1e6 * seconds / steps:.1f} | "
            f"{CALLS[label] / steps:.2f} |"
        )
    lines.append(f"| **total (timed)** | 100% | {1e6 * total / steps:.1f} | |")
    lines += [
        "",
        f"{steps} steps in {wall:.2f} s wall ({1e6 * wall / steps:.1f} µs per step), "
        f"{summary['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s, "
        f"{summary['neighbour_rebuilds']} rebuilds (one every "
        f"{steps / max(summary['neighbour_rebuilds'], 1):.0f} steps), "
        f"{summary['particles_discharged']} particles discharged.",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print the profile of the fig1 scene."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40_000)
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    args = parser.parse_args(argv)
    summary, wall = profile(args.steps, args.overrides)
    print(table(summary, wall))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
