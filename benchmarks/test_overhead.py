"""A scene pays nothing for what it does not use: tangential springs, walls, observers.

Each test runs variants that follow the very same trajectory and differ only in machinery
that is present but idle, interleaving their timed rounds (best of several) so that a busy
machine slows them alike, and stores seconds per step and the ratios in extra_info:

- springs: no tangential history (hertz + dashpot + viscous shear) against the same model
  plus a law that declares a history column and adds nothing (the history machinery alone:
  pair keys, sorting, carrying across rebuilds), and against the paper's model (+ cundall);
- walls: a granular gas in free space (no wall discs, no line walls) against the same gas
  with a rough particle-wall box, or a line-wall box, far out of reach;
- observers: no observer against an observer whose trigger never fires, an observer with no
  trigger, and snapshots every 100 steps (which pays for what it asks).

What is asserted is structural (no history columns or pair keys without a history law, no
wall contacts in a scene without walls, an idle observer never called); never a time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import hoppers
import numpy as np
import pytest

import granflow

ROUNDS = 5


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "n" in metafunc.fixturenames:
        tiny = metafunc.config.getoption("--bench-size") == "tiny"
        metafunc.parametrize("n", [200] if tiny else [1_500, 10_000], ids=lambda n: f"N{n}")


def steps_for(n: int) -> int:
    """Steps per timed round: about 1e6 particle-steps (at least 5)."""
    return 5 if n <= 300 else max(5, round(1e6 / n))


def compare(
    variants: dict[str, granflow.Simulation], steps: int, rounds: int = ROUNDS
) -> dict[str, float]:
    """Best seconds per step of each variant over ``rounds`` interleaved rounds."""
    best = dict.fromkeys(variants, math.inf)
    for sim in variants.values():
        sim.run(5)  # first rebuild and forces out of the way
    for _ in range(rounds):
        for name, sim in variants.items():
            tick = time.perf_counter()
            sim.run(steps)
            best[name] = min(best[name], (time.perf_counter() - tick) / steps)
    return best


def same_positions(a: granflow.Simulation, b: granflow.Simulation) -> float:
    """Largest distance between the same particle (by id) in two runs."""
    (ia, pa, _, _), (ib, pb, _, _) = a.state.live(), b.state.live()
    assert np.array_equal(np.sort(ia), np.sort(ib))
    return float(np.abs(pa[np.argsort(ia)] - pb[np.argsort(ib)]).max(initial=0.0))


def report(benchmark: Any, costs: dict[str, float], baseline: str, n: int) -> None:
    """Seconds per step, particle-steps per second and the ratio to ``baseline``."""
    benchmark.extra_info.update(
        n=n,
        seconds_per_step=costs,
        particle_steps_per_s={k: n / v for k, v in costs.items()},
        ratio_to_baseline={k: v / costs[baseline] for k, v in costs.items()},
        baseline=baseline,
    )


def timed(benchmark: Any, fn: Callable[[], dict[str, float]]) -> dict[str, float]:
    costs = benchmark.pedantic(fn, rounds=1, iterations=1)
    assert all(math.isfinite(c) and c > 0 for c in costs.values())
    return costs


# -- tangential springs ----------------------------------------------------------------------
class HistoryOnly(granflow.ForceLaw):
    """Declares a per-contact history column and adds no force: what the history machinery
    costs by itself."""

    phase = "tangential"
    history = ("idle",)

    def add_forces(self, contacts: granflow.ContactBatch) -> None:
        pass


class _HistoryOnlyPlugin:
    @granflow.hookimpl
    def granflow_force_laws(self) -> dict[str, type]:
        return {"history_only": HistoryOnly}


def test_no_springs_no_history_cost(benchmark: Any, n: int) -> None:
    """Without a tangential spring no history is allocated, keyed or carried."""
    plugins = granflow.PluginManager()
    plugins.register(_HistoryOnlyPlugin(), "history-only")
    pile = hoppers.flowing_hopper(n)
    no_spring = hoppers.FORCE_MODELS["hertz+dashpot+shear"]
    variants = {
        "no_springs": hoppers.from_pile(pile, forces=no_spring, plugins=plugins),
        "history_machinery_idle": hoppers.from_pile(
            pile, forces={**no_spring, "history_only": {}}, plugins=plugins
        ),
        "cundall_springs": hoppers.from_pile(pile, forces=hoppers.PAPER_FORCES, plugins=plugins),
    }
    costs = timed(benchmark, lambda: compare(variants, steps_for(n)))
    report(benchmark, costs, "no_springs", n)
    bare = variants["no_springs"].engine.pairs
    idle = variants["history_machinery_idle"].engine.pairs
    assert bare.history_columns == () and bare.history == {} and len(bare.keys) == 0
    assert idle.history_columns == ("idle",) and len(idle.keys) == idle.size > 0
    # the idle law changes nothing; contacts come in key order, so sums differ in rounding
    assert same_positions(variants["no_springs"], variants["history_machinery_idle"]) < 1e-9


# -- walls -----------------------------------------------------------------------------------
def gas_data(n: int, walls: str | None) -> dict[str, Any]:
    """n d0 discs (w = 0.1) on a jittered square grid at area fraction ~0.5, random
    velocities (rms 1), no gravity, the paper's model; ``walls``: None, "particle" or "line"
    (a box ten times the cloud's size, which nothing reaches during the benchmark)."""
    rng = np.random.default_rng(3)
    side = math.ceil(math.sqrt(n))
    pitch = 1.25
    grid = np.array([(i, j) for i in range(side) for j in range(side)][:n], float) * pitch
    grid += rng.uniform(-0.05, 0.05, grid.shape)
    vel = rng.normal(0.0, 1.0 / math.sqrt(2.0), (n, 2))
    diam = hoppers.draw_diameters(n, 0.1, rng)
    data: dict[str, Any] = {
        "scene": {"name": f"gas{n}", "dt": 2e-4, "steps": 1, "gravity": 0.0, "seed": 1},
        "particles": {
            "positions": grid.tolist(),
            "velocities": vel.tolist(),
            "diameters": diam.tolist(),
        },
        "forces": dict(hoppers.PAPER_FORCES),
    }
    if walls is not None:
        half = 5.0 * side * pitch
        c = 0.5 * side * pitch
        corners = [[c - half, c - half], [c + half, c - half], [c + half, c + half]]
        corners.append([c - half, c + half])
        segments = [{"a": corners[k], "b": corners[(k + 1) % 4]} for k in range(4)]
        model = "particle_wall" if walls == "particle" else "line_wall"
        data["walls"] = {"model": model, "segments": segments}
    return data


def test_no_walls_no_wall_cost(benchmark: Any, n: int) -> None:
    """Without walls there are no wall discs, no line-wall group and no wall candidates."""
    variants = {
        "no_walls": granflow.Simulation(granflow.Scene(gas_data(n, None))),
        "particle_walls_out_of_reach": granflow.Simulation(granflow.Scene(gas_data(n, "particle"))),
        "line_walls_out_of_reach": granflow.Simulation(granflow.Scene(gas_data(n, "line"))),
    }
    costs = timed(benchmark, lambda: compare(variants, steps_for(n)))
    report(benchmark, costs, "no_walls", n)
    bare = variants["no_walls"]
    assert bare.state.n_walls == 0 and bare.engine.lines is None
    assert len(bare.engine.contact_groups) == 1
    assert variants["particle_walls_out_of_reach"].state.n_walls > 0
    lines = variants["line_walls_out_of_reach"].engine.lines
    assert lines is not None and lines.size == 0  # nothing near a wall
    hashes = {sim.state.sha256() for sim in variants.values()}
    assert len(hashes) == 1  # walls out of reach change nothing


# -- observers -------------------------------------------------------------------------------
class CountingObserver(granflow.Observer):
    """Counts its calls; ``trigger`` as given (None: only start, events and end)."""

    def __init__(self, trigger: granflow.triggers.Trigger | None) -> None:
        self.trigger = trigger
        self.observed = 0

    def observe(self, simulation: granflow.Simulation) -> None:
        self.observed += 1


def test_no_observers_no_observer_cost(benchmark: Any, n: int) -> None:
    """An observer that asks for nothing is never called between events."""
    pile = hoppers.flowing_hopper(n)
    never = CountingObserver(granflow.At([10**12]))
    untriggered = CountingObserver(None)
    every_100 = CountingObserver(granflow.Periodic(100))

    def with_observer(observer: granflow.Observer | None) -> granflow.Simulation:
        sim = hoppers.from_pile(pile)
        if observer is not None:
            sim.observers.append(observer)
        return sim

    variants = {
        "no_observers": with_observer(None),
        "observer_never_due": with_observer(never),
        "observer_without_trigger": with_observer(untriggered),
        "observer_every_100_steps": with_observer(every_100),
    }
    steps = steps_for(n)
    costs = timed(benchmark, lambda: compare(variants, steps))
    report(benchmark, costs, "no_observers", n)
    assert never.observed == 0 and untriggered.observed == 0
    assert every_100.observed >= (ROUNDS * steps) // 100
    assert len({sim.state.sha256() for sim in variants.values()}) == 1
