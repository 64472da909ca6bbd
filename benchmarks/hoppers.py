"""Hoppers of any size for the benchmarks: a dense deposit, a settled pile cached as a
checkpoint, the flowing hopper, and either with another force model, integrator or dt.

The hopper is the paper's Fig. 1 (theta = 30 deg, D = 8 d0, about 1,500 particles) scaled
by L = sqrt(N / 1500): outlet D = 8 L (rounded, at least 6 d0), walls a few d0 above the
pile. The pile starts as a deposit in which every particle rests on two others (or on one
and the floor), already squeezed to about its static overlaps, so that it is mechanically
stable from the start instead of falling from a random gas; a drag then damps what motion
remains. A gate (``sources.outlet.opens_at``) holds the pile; the flowing hopper is the
settled pile FLOW_STEPS steps after the gate was removed.

Both are checkpoints (``Simulation.checkpoint``), kept in memory for the session and on disk
under ``.benchmarks/piles/``, keyed by N and a hash of the recipe's constants, so a changed
recipe never reuses a stale pile (bump RECIPE_VERSION for a change they do not name).
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

import granflow
from granflow import checkpoint

THETA = 30.0  # the paper's Fig. 1 opening angle, degrees
BASE_N = 1500  # particles of the paper's Fig. 1
BASE_OUTLET = 8.0  # its outlet, d0
GAP = 1e-3  # clearance between touching neighbours in the deposit, d0
# particles.start_overlap of a deposit or of a pile started anew from its positions: above
# their static overlaps (1.5 % of d0 at the bottom of 100,000) and a flow's, below the check
START_OVERLAP = 0.1
SETTLE_SPEED = 0.1  # a pile counts as settled when no particle moves faster (d0 / s)
DEPOSIT_DENSITY = 1.02  # particles per d0^2 of the deposit (measured at N = 300 to 10,000)
LOAD_FACTOR = 0.75  # contact force / weight of the unit column above (measured 0.6 to 1.0)
DRAG_LENGTH = 600.0  # settling drag rate times pile height, d0 / s (best of 600, 3000 tried)
DRAG_MAX = 50.0  # largest settling drag rate, 1/s
DRAG_EVERY = 10  # steps between two applications of the settling drag
SETTLE_FREE = 500  # steps without drag at the end of settling
FLOW_STEPS = 1500  # steps from opening the gate to the flowing hopper's start (0.3 s)
RECIPE_VERSION = 1  # bump when the deposit or the settling changes in a way not listed
CACHE_DIR = Path(
    os.environ.get(
        "GRANFLOW_PILE_CACHE", Path(__file__).resolve().parent.parent / ".benchmarks/piles"
    )
)

PAPER_FORCES: dict[str, dict[str, Any]] = {
    "hertz": {"Y": 1e6},
    "normal_dashpot": {"gamma": 500.0},
    "viscous_shear": {"gamma_s": 100.0},
    "cundall": {"k_s": 1000.0, "mu": 0.5},
}

# The force-model ladder of the benchmarks, cheapest first; the last is the paper's model.
# Hooke's k = 2e5 gives about the Hertz contact time of a fig1 impact (3.5 ms against 3.3).
FORCE_MODELS: dict[str, dict[str, dict[str, Any]]] = {
    "hooke": {"hooke": {"k": 2e5}},
    "hertz": {"hertz": {"Y": 1e6}},
    "hertz+dashpot": {"hertz": {"Y": 1e6}, "normal_dashpot": {"gamma": 500.0}},
    "hertz+dashpot+shear": {
        "hertz": {"Y": 1e6},
        "normal_dashpot": {"gamma": 500.0},
        "viscous_shear": {"gamma_s": 100.0},
    },
    "paper": PAPER_FORCES,
}

INTEGRATORS = ("velocity_verlet", "semi_implicit_euler", "gear5")


# -- geometry -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Geometry:
    """A scaled Fig. 1 hopper: opening angle, outlet and the deposit's fill height."""

    n: int
    theta: float
    outlet: float

    @classmethod
    def for_count(cls, n: int) -> Geometry:
        """The Fig. 1 hopper scaled by sqrt(n / 1500), the outlet at least 6 d0 (narrower
        ones clog at once with these particles)."""
        scale = math.sqrt(max(n, 1) / BASE_N)
        return cls(n, THETA, float(max(6, round(BASE_OUTLET * scale))))


def fill_height(geometry: Geometry, n: int, density: float = DEPOSIT_DENSITY) -> float:
    """Height of n particles deposited at ``density`` particles per d0^2 in the wedge."""
    tan_h = math.tan(math.radians(geometry.theta) / 2.0)
    area = n / density  # D h + h^2 tan(theta / 2) = area
    return (-geometry.outlet + math.sqrt(geometry.outlet**2 + 4.0 * tan_h * area)) / (2 * tan_h)


def static_overlap(
    geometry: Geometry, n: int, load: float = LOAD_FACTOR, Y: float = 1e6, g: float = 10.0
) -> Callable[[float], float]:
    """The mean Hertz overlap of a contact at height y of a pile of n particles:
    (load g (H - y) / Y)^(2/3), the contact force being ``load`` times the weight of a
    column of unit width above it (measured in a settled fig1-sized pile: 0.6 at the
    bottom to 1.0 near the top)."""
    top = fill_height(geometry, n)

    def overlap(y: float) -> float:
        return (load * g * max(top - y, 0.0) / Y) ** (2.0 / 3.0)

    return overlap


def draw_diameters(n: int, width: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian diameters around 1 of relative width ``width``, truncated at two widths,
    as the engine draws them."""
    d = np.ones(n)
    if width > 0:
        bad = np.ones(n, bool)
        while bad.any():
            d[bad] = 1.0 + width * rng.standard_normal(int(bad.sum()))
            bad = (d < 1.0 - 2.0 * width) | (d > 1.0 + 2.0 * width)
    return d


def _rest_on_two(a: complex, ra: float, b: complex, rb: float) -> complex | None:
    """The upper point at distance ``ra`` from a and ``rb`` from b (a left of b)."""
    ab = b - a
    length = abs(ab)
    if length <= 1e-12 or length >= ra + rb or length <= abs(ra - rb):
        return None
    along = (ra * ra - rb * rb + length * length) / (2.0 * length)
    height = math.sqrt(max(ra * ra - along * along, 0.0))
    unit = ab / length
    return a + along * unit + height * 1j * unit


class _Grid:
    """Placed discs binned in square cells of side ``cell`` (>= the largest contact
    distance), for neighbour look-ups during the deposit."""

    def __init__(self, cell: float) -> None:
        self.cell = cell
        self.cells: dict[tuple[int, int], list[int]] = {}

    def key(self, z: complex) -> tuple[int, int]:
        return math.floor(z.real / self.cell), math.floor(z.imag / self.cell)

    def add(self, k: int, z: complex) -> None:
        self.cells.setdefault(self.key(z), []).append(k)

    def near(self, z: complex) -> list[int]:
        cx, cy = self.key(z)
        found: list[int] = []
        for ix in range(cx - 1, cx + 2):
            for iy in range(cy - 1, cy + 2):
                found += self.cells.get((ix, iy), ())
        return found

    def box(self, x0: float, x1: float, y0: float, y1: float) -> list[int]:
        (ax, ay), (bx, by) = self.key(complex(x0, y0)), self.key(complex(x1, y1))
        found: list[int] = []
        for ix in range(ax, bx + 1):
            for iy in range(ay, by + 1):
                found += self.cells.get((ix, iy), ())
        return found


def deposit(
    diameters: np.ndarray,
    geometry: Geometry,
    rng: np.random.Generator,
    walls: tuple[np.ndarray, np.ndarray],
    gap: float = GAP,
    squeeze: Callable[[float], float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """A dense, stable deposit of ``diameters`` in the wedge, on the floor y = 0, against
    the fixed wall discs ``walls`` = (positions, diameters).

    A cursor sweeps the wedge left to right, layer after layer (a sweep accepts only places
    below a ceiling that rises when a sweep finds none). Each particle (taken in random
    order) goes to the lowest resting place just right of the cursor: on two discs (placed
    or wall) with its centre between theirs, or on one disc and the floor, clear of every
    other disc, so every particle is held. Touching pairs are ``gap - squeeze(y)`` apart
    (negative: overlapping), ``squeeze`` being the overlap the pile will carry at height y,
    so that the deposit starts near its static compression. Returns (positions, diameters)
    in placement order; raises ValueError if the deposit stalls.
    """
    tan_h = math.tan(math.radians(geometry.theta) / 2.0)
    d_out = geometry.outlet
    pool = list(rng.permutation(np.asarray(diameters, float)))
    d_max = max(pool, default=1.0)
    wall_pos, wall_diam = walls
    n_fixed = len(wall_pos)
    zs: list[complex] = [complex(z) for z in wall_pos]
    ds: list[float] = [float(d) for d in wall_diam]
    grid = _Grid(d_max + 2.0 * gap)
    for k, z in enumerate(zs):
        grid.add(k, z)
    column = 0.25  # resolution of the surface profile
    surface: dict[int, float] = {}  # x bin -> highest top (y + r) of the particles over it

    def half_width(y: float) -> float:
        return 0.5 * d_out + y * tan_h

    def clearance(y: float) -> float:
        return gap - (squeeze(y) if squeeze is not None else 0.0)

    def fits(p: complex, d: float, c: float) -> bool:
        if p.imag < 0.5 * d + c - 1e-12 or abs(p.real) > half_width(p.imag):
            return False
        limit = c - 0.5 * abs(gap)
        return all(abs(p - zs[k]) >= 0.5 * (d + ds[k]) + limit for k in grid.near(p))

    def profile(x0: float, x1: float) -> tuple[float, float]:
        bins = range(math.floor(x0 / column), math.floor(x1 / column) + 1)
        tops = [surface[b] for b in bins if b in surface]
        return (min(tops), max(tops)) if tops else (0.0, 0.0)

    cursor = -half_width(0.0)
    ceiling = 1.5 * d_max  # a sweep fills only resting places below this height
    placed_in_sweep = 0
    empty_sweeps = 0
    while pool:
        d = pool[-1]
        x0, x1 = cursor - 0.25, cursor + 1.25 * d_max
        low, high = profile(x0 - d_max, x1 + d_max)
        c = clearance(0.5 * (low + high))
        r_floor = 0.5 * d + c
        reach = 1.2 * d_max
        y_lo = low - 1.5 * d_max  # only discs near the surface can carry another
        supports = [
            k
            for k in grid.box(x0 - reach, x1 + reach, y_lo, high + d_max)
            if x0 - reach <= zs[k].real <= x1 + reach and zs[k].imag >= y_lo
        ]
        supports.sort(key=lambda k: zs[k].real)
        spots: list[complex] = []
        for ia, ka in enumerate(supports):
            za, sa = zs[ka], 0.5 * (d + ds[ka]) + c
            for kb in supports[ia + 1 :] if za.real <= x1 else ():  # on two discs
                zb = zs[kb]
                sb = 0.5 * (d + ds[kb]) + c
                if zb.real - za.real >= sa + sb:
                    break
                if zb.real < x0:
                    continue
                p = _rest_on_two(za, sa, zb, sb)
                if p is not None and za.real < p.real < zb.real:
                    spots.append(p)
            dy = r_floor - za.imag  # on this disc and the floor
            if abs(dy) < sa:
                dx = math.sqrt(sa * sa - dy * dy)
                spots += [complex(za.real + dx, r_floor), complex(za.real - dx, r_floor)]
        spots.sort(key=lambda p: p.imag)
        best = next(
            (p for p in spots if x0 <= p.real <= x1 and p.imag <= ceiling and fits(p, d, c)),
            None,
        )
        if best is not None:
            k = len(zs)
            zs.append(best)
            ds.append(pool.pop())
            grid.add(k, best)
            top = best.imag + 0.5 * d
            for b in range(
                math.floor((best.real - 0.5 * d) / column),
                math.floor((best.real + 0.5 * d) / column) + 1,
            ):
                surface[b] = max(surface.get(b, 0.0), top)
            cursor = best.real
            placed_in_sweep += 1
            continue
        cursor += 1.25 * d_max
        if cursor > half_width(ceiling):
            cursor = -half_width(ceiling)
            if placed_in_sweep == 0:
                ceiling += 0.5 * d_max
                empty_sweeps += 1
                if empty_sweeps > 10:
                    raise ValueError(f"deposit stalled with {len(pool)} particles left")
            else:
                empty_sweeps = 0
            placed_in_sweep = 0
    return np.array(zs[n_fixed:], np.complex128), np.array(ds[n_fixed:])


# -- scenes ---------------------------------------------------------------------------------
def pile_scene_data(
    n: int,
    *,
    width: float = 0.1,
    seed: int = 1,
    dt: float = 2e-4,
    forces: dict[str, dict[str, Any]] | None = None,
    integrator: str = "velocity_verlet",
) -> dict[str, Any]:
    """Scene tables of a closed, scaled Fig. 1 hopper holding a fresh deposit of n particles.

    The walls come from the scene's seed before any particle is placed, so a scene with the
    same tables and no particles builds the very wall discs the deposit rests on."""
    geometry = Geometry.for_count(n)
    height = math.ceil(1.1 * fill_height(geometry, n) + 5.0)
    data: dict[str, Any] = {
        "scene": {"name": f"pile{n}", "seed": seed, "dt": dt, "steps": 1, "gravity": 10.0},
        "hopper": {"theta": geometry.theta, "outlet": geometry.outlet, "height": float(height)},
        "walls": {"model": "particle_wall", "diameters": [0.4, 0.8], "friction": True},
        "particles": {"count": 0, "width": width, "mass_law": "sphere"},
        "forces": copy.deepcopy(forces if forces is not None else PAPER_FORCES),
        "integrator": {"name": integrator},
        # the gate stays shut (for 3e9 steps); flowing hoppers remove it
        "sources": {"outlet": {"below": -2.0, "every": 10, "opens_at": 3.0e9 * dt}},
    }
    empty = granflow.Simulation(granflow.Scene(data))
    walls = (
        empty.state.pos_all[: empty.state.n_walls],
        empty.state.diam_all[: empty.state.n_walls],
    )
    rng = np.random.default_rng(seed + 1)
    squeeze = static_overlap(geometry, n)
    pos, diam = deposit(draw_diameters(n, width, rng), geometry, rng, walls, squeeze=squeeze)
    data["particles"] = {
        "positions": np.column_stack((pos.real, pos.imag)).tolist(),
        "diameters": diam.tolist(),
        "width": width,
        "mass_law": "sphere",
        "start_overlap": START_OVERLAP,  # the deposit starts squeezed on purpose
    }
    return data


def _kinetic_state(sim: granflow.Simulation) -> tuple[float, float]:
    s = sim.state
    speed = np.abs(s.vel[s.alive])
    return float(speed.max(initial=0.0)), float(np.mean(speed**2)) if len(speed) else 0.0


@dataclass
class Pile:
    """A hopper state to start benchmarks from: its checkpoint and how it was made.

    ``flowing`` is False for the settled pile (gate shut) and True for the flowing hopper
    (the settled pile ``steps`` steps after its gate was removed)."""

    n: int
    blob: bytes
    flowing: bool
    steps: int
    max_speed: float
    rms_speed: float
    particles: int
    wall_discs: int

    def info(self) -> dict[str, Any]:
        """How the state was made, for a benchmark's extra_info."""
        return {
            "start_state": "flowing" if self.flowing else "settled",
            "start_steps": self.steps,
            "start_max_speed": self.max_speed,
            "start_rms_speed": self.rms_speed,
            "start_particles": self.particles,
            "wall_discs": self.wall_discs,
        }


def _pile(n: int, sim: granflow.Simulation, flowing: bool, steps: int) -> Pile:
    vmax, ms = _kinetic_state(sim)
    s = sim.state
    return Pile(n, sim.checkpoint(), flowing, steps, vmax, math.sqrt(ms), s.n_alive, s.n_walls)


def settle_budget(n: int) -> int:
    """Most settling steps for n particles: 20,000 up to 20,000 particles, then 6,000
    (a 100,000-particle pile creeps for longer than a benchmark should spend on it)."""
    return 20_000 if n <= 20_000 else 6_000


def settle(
    n: int,
    max_steps: int | None = None,
    width: float = 0.1,
    seed: int = 1,
    progress: Callable[[int, float], None] | None = None,
) -> Pile:
    """Deposit n particles in the closed hopper and run the paper's model until no particle
    moves faster than SETTLE_SPEED (or ``max_steps``); returns the checkpoint.

    While settling, every DRAG_EVERY steps the velocities are scaled by exp(-c DRAG_EVERY
    dt), a drag of rate c = DRAG_LENGTH / H (H the pile's height, c at most DRAG_MAX) that
    damps the pile's slow collective modes (the pile bouncing on its contacts, which the
    contact dashpots barely touch) and its creep; the last SETTLE_FREE steps run without it,
    and the speeds reported are those at the end. Tall piles creep for long (the Cundall
    springs, k_s = 1000, are soft against the loads deep down): settle_budget caps the
    steps, and the Pile says how fast its particles still move.
    """
    max_steps = settle_budget(n) if max_steps is None else max_steps
    sim = granflow.Simulation(granflow.Scene(pile_scene_data(n, width=width, seed=seed)))
    top = float(sim.state.pos.imag.max(initial=1.0))
    rate = min(DRAG_MAX, DRAG_LENGTH / max(top, 1.0))
    factor = math.exp(-rate * DRAG_EVERY * sim.dt)
    steps = 0
    while steps < max_steps:
        for _ in range(500 // DRAG_EVERY):
            sim.run(DRAG_EVERY)
            sim.state.vel[:] *= factor
        steps += 500
        vmax, _ = _kinetic_state(sim)
        if progress is not None:
            progress(steps, vmax)
        if vmax < 0.5 * SETTLE_SPEED:  # half, as the drag is about to stop
            break
    sim.run(SETTLE_FREE)
    return _pile(n, sim, False, steps + SETTLE_FREE)


def start_flow(pile: Pile, steps: int = FLOW_STEPS) -> Pile:
    """The settled pile with its gate removed, ``steps`` steps later."""
    sim = granflow.Simulation.from_checkpoint(pile.blob)
    open_gate(sim)
    sim.run(steps)
    return _pile(pile.n, sim, True, steps)


def _recipe_key(n: int, kind: str) -> str:
    recipe = json.dumps(
        {
            "kind": kind,
            "n": n,
            "outlet": Geometry.for_count(n).outlet,
            "theta": THETA,
            "gap": GAP,
            "settle_speed": SETTLE_SPEED,
            "budget": settle_budget(n),
            "flow_steps": FLOW_STEPS if kind == "flow" else None,
            "drag": [DRAG_LENGTH, DRAG_MAX, DRAG_EVERY, SETTLE_FREE],
            "forces": PAPER_FORCES,
            "granflow": granflow.__version__,
            "checkpoint": checkpoint.FORMAT,  # a cached pile is a checkpoint of this format
            "recipe": RECIPE_VERSION,
            "density": DEPOSIT_DENSITY,
            "load": LOAD_FACTOR,
        },
        sort_keys=True,
    )
    return hashlib.sha256(recipe.encode()).hexdigest()[:12]


def _cached(kind: str, n: int, build: Callable[[], Pile]) -> Pile:
    path = CACHE_DIR / f"{kind}-{n}-{_recipe_key(n, kind)}.npz"
    if path.exists():
        with np.load(path) as f:
            info = json.loads(bytes(f["info"]).decode())
            return Pile(n=n, blob=bytes(f["blob"]), **info)
    pile = build()
    path.parent.mkdir(parents=True, exist_ok=True)
    info = {k: v for k, v in vars(pile).items() if k not in ("n", "blob")}
    tmp = path.with_suffix(".tmp.npz")
    np.savez(
        tmp,
        blob=np.frombuffer(pile.blob, np.uint8),
        info=np.frombuffer(json.dumps(info).encode(), np.uint8),
    )
    tmp.replace(path)
    return pile


@cache
def settled_pile(n: int) -> Pile:
    """The settled pile of n particles: from memory, from ``.benchmarks/piles/``, or built."""
    return _cached("pile", n, lambda: settle(n))


@cache
def flowing_hopper(n: int) -> Pile:
    """The flowing hopper of n particles: FLOW_STEPS steps after the settled pile's gate
    opened; cached like the pile."""
    return _cached("flow", n, lambda: start_flow(settled_pile(n)))


def open_gate(sim: granflow.Simulation) -> None:
    """Remove the outlet's gate now: the hopper starts to flow."""
    for source in sim.sources:
        if hasattr(source, "open"):
            source.open(sim)


def from_pile(
    pile: Pile,
    forces: dict[str, dict[str, Any]] | None = None,
    integrator: str = "velocity_verlet",
    dt: float | None = None,
    observers: dict[str, dict[str, Any]] | None = None,
    plugins: granflow.PluginManager | None = None,
    dtype: str = "float64",
) -> granflow.Simulation:
    """A simulation continuing from ``pile`` (settled or flowing), with another force model,
    integrator, time step, observers or contact precision ``dtype`` (``plugins``: a
    manager knowing extra plugins).

    The paper's model with velocity Verlet resumes the checkpoint exactly. Any other choice
    starts a new scene from the pile's positions, velocities and diameters (same walls, as
    the walls come from the same seed); its contact history (the Cundall springs) and the
    integrator's own state start from zero.
    """
    sim = granflow.Simulation.from_checkpoint(pile.blob)
    same = (forces is None or forces == PAPER_FORCES) and integrator == "velocity_verlet"
    if not same or dt is not None or observers or dtype != "float64":
        data = copy.deepcopy(sim.scene.data)
        ids, pos, vel, diam = sim.state.live()
        p = data["particles"]
        p["positions"] = np.column_stack((pos.real, pos.imag)).tolist()
        p["velocities"] = np.column_stack((vel.real, vel.imag)).tolist()
        p["diameters"] = diam.tolist()
        p["start_overlap"] = START_OVERLAP  # the pile's own overlaps, settled or flowing
        data["forces"] = copy.deepcopy(forces if forces is not None else PAPER_FORCES)
        data["integrator"] = {"name": integrator}
        if dt is not None:
            data["scene"]["dt"] = dt
            data["sources"]["outlet"]["opens_at"] = 3.0e9 * dt
        if observers:
            data["observers"] = copy.deepcopy(observers)
        if dtype != "float64":
            data.setdefault("numerics", {})["dtype"] = dtype
        sim = granflow.Simulation(granflow.Scene(data), plugins)
    if pile.flowing:
        open_gate(sim)  # a new scene has its gate again
    return sim


# -- measuring -------------------------------------------------------------------------------
def sizes(config: Any) -> tuple[int, ...]:
    """Particle counts of the benchmarks for ``--bench-size`` (tiny: about 200)."""
    return (200,) if config.getoption("--bench-size") == "tiny" else (1_500, 10_000, 100_000)


def measured_steps(n: int) -> tuple[int, int]:
    """(steps per round, rounds) at n particles: about 2e6 particle-steps a round, at
    least 5 steps (tiny runs: 5 steps, 1 round)."""
    if n <= 300:
        return 5, 1
    return max(5, round(2e6 / n)), 3


def contacts_touching(sim: granflow.Simulation) -> int:
    """Contacts now touching, over every contact group."""
    return sum(int(np.count_nonzero(g.touch)) for g in sim.engine.contact_groups if g.size)


class StepTimer:
    """Runs ``sim.run(steps)`` as a benchmark target and keeps its own tally of wall time and
    particle-steps, so that the rate is known even with ``--benchmark-disable``."""

    def __init__(self, sim: granflow.Simulation, steps: int) -> None:
        self.sim = sim
        self.steps = steps
        self.seconds = 0.0
        self.particle_steps = 0
        self.rebuilds = 0

    def __call__(self) -> None:
        sim = self.sim
        alive, rebuilds = sim.state.n_alive, sim.engine.neighbours.rebuilds
        tick = time.perf_counter()
        sim.run(self.steps)
        self.seconds += time.perf_counter() - tick
        self.particle_steps += self.steps * alive
        self.rebuilds += sim.engine.neighbours.rebuilds - rebuilds

    def info(self) -> dict[str, Any]:
        """The measured rate and what it was measured on."""
        steps = self.particle_steps / max(self.sim.state.n_alive, 1)
        return {
            "particle_steps_per_s": self.particle_steps / self.seconds if self.seconds else 0.0,
            "seconds_per_step": self.seconds / max(steps, 1),
            "measured_particle_steps": self.particle_steps,
            "rebuilds_while_measured": self.rebuilds,
            "particles_alive": self.sim.state.n_alive,
            "contacts_touching": contacts_touching(self.sim),
            "pair_candidates": self.sim.engine.pairs.size,
        }


def bench_run(benchmark: Any, sim: granflow.Simulation, n: int, warmup: int = 5) -> dict[str, Any]:
    """Warm ``sim`` up (first rebuild, first forces), then time it with pytest-benchmark's
    pedantic mode; returns the extra_info it stored."""
    sim.run(warmup)
    steps, rounds = measured_steps(n)
    timer = StepTimer(sim, steps)
    benchmark.pedantic(timer, rounds=rounds, iterations=1)
    summary = sim.summary()
    for key, value in summary.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise AssertionError(f"summary {key} is not finite: {value}")
    info = timer.info() | {"n": n, "steps_per_round": steps, "rounds": rounds}
    benchmark.extra_info.update(info)
    return info
