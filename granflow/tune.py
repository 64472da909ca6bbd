"""The neighbour list's skin chosen by measurement, as HOOMD-blue's ``NeighborListBuffer``
tunes its buffer for the least time per step.

A wider skin rebuilds the lists less often but lists more pairs, so every step works
longer lists; the best skin is a property of the scene, its state and the machine. ``tune``
runs the scene until its particles have landed (``warmup_steps``), checkpoints it, and then
times ``steps`` steps of a copy restored from that checkpoint at each skin of a ladder, in
``rounds`` alternating rounds (the ladder forwards, then backwards), keeping each skin's best:
every skin starts from the same state, and a load that comes and goes falls on all of them.
The copies are built from the checkpoint, so the tuning draws nothing from the run's random
stream and writes nothing.

Timings differ from run to run, and the skin changes the order of the contacts and so the
last bits of a run. The choice is therefore a recorded step of its own: ``granflow tune``
prints it (and writes a scene with it); ``[neighbours] skin = "auto"`` tunes when the run is
built and the run then holds the number (its scene, summary and checkpoints), so that a rerun
with that number, or a resume, gives the same bits.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from . import checkpoint
from .errors import SceneError
from .plugins import PluginManager, default_manager
from .scene import Scene
from .scene_keys import AUTO, DEFAULT_SKIN, MAX_SKIN

if TYPE_CHECKING:
    from .simulation import Simulation

LADDER = (0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0)  # skins tried by default, in d0
STEPS = 300  # steps timed per skin and round
ROUNDS = 3

Measure = Callable[["Simulation", int], float]  # (copy, steps) -> seconds it took


def timed(sim: Simulation, steps: int) -> float:
    """The wall-clock seconds ``steps`` steps of ``sim`` take."""
    tick = time.perf_counter()
    sim.run(steps)
    return time.perf_counter() - tick


def cpu_timed(sim: Simulation, steps: int) -> float:
    """The process's CPU seconds for ``steps`` steps of ``sim``: on a machine shared with
    other jobs, what the steps cost without the time the others ran (one thread: with
    ``numerics.threads`` it adds the threads' times, which is not the wall clock's)."""
    tick = time.process_time()
    sim.run(steps)
    return time.process_time() - tick


@dataclass(frozen=True)
class Trial:
    """One skin's measurement: its best time over the rounds and what the steps did."""

    skin: float
    seconds: float  # the best of the rounds, for ``steps`` steps
    steps: int
    rebuilds: int  # during the timed steps
    pairs: int  # contact candidates at the end of the timed steps
    particles: float  # particles in play, the mean of the start and the end

    @property
    def us_per_step(self) -> float:
        return 1e6 * self.seconds / self.steps

    @property
    def rebuild_interval(self) -> float:
        """Steps per rebuild (inf where none fell within the timed steps)."""
        return self.steps / self.rebuilds if self.rebuilds else math.inf

    @property
    def pairs_per_particle(self) -> float:
        return self.pairs / self.particles if self.particles else 0.0

    @property
    def particle_steps_per_s(self) -> float:
        return self.particles * self.steps / self.seconds if self.seconds > 0 else math.inf


@dataclass(frozen=True)
class Tuning:
    """The ladder's measurements, from the state after ``warmup`` steps, and the baseline
    skin (the scene's own, or the default 0.2 d0) the best one is compared with."""

    trials: tuple[Trial, ...]
    baseline: float
    warmup: int
    rounds: int

    @property
    def best(self) -> Trial:
        """The skin with the least time per step."""
        return min(self.trials, key=lambda t: t.seconds)

    @property
    def speedup(self) -> float:
        """Time per step at the baseline skin over that at the best."""
        base = next(t for t in self.trials if t.skin == self.baseline)
        return base.seconds / self.best.seconds

    def table(self) -> list[str]:
        """The measurements as lines of text, the best marked."""
        lines = ["skin | rebuild every (steps) | pairs / particle | us / step | particle-steps/s"]
        for t in self.trials:
            mark = (
                "  <- best"
                if t is self.best
                else ("  (baseline)" if t.skin == self.baseline else "")
            )
            lines.append(
                f"{t.skin:g} | {t.rebuild_interval:.1f} | {t.pairs_per_particle:.2f} | "
                f"{t.us_per_step:.1f} | {t.particle_steps_per_s:.3g}{mark}"
            )
        return lines

    def to_dict(self) -> dict[str, Any]:
        """JSON-able: what a run's summary keeps of the tuning that chose its skin."""
        return {
            "skin": self.best.skin,
            "baseline": self.baseline,
            "speedup": self.speedup,
            "warmup": self.warmup,
            "steps": self.best.steps,
            "rounds": self.rounds,
            "trials": [
                {
                    "skin": t.skin,
                    "us_per_step": t.us_per_step,
                    "rebuild_interval": t.rebuild_interval if t.rebuilds else None,
                    "pairs_per_particle": t.pairs_per_particle,
                }
                for t in self.trials
            ],
        }


def warmup_steps(scene: Scene, top: float, bottom: float) -> int:
    """Steps until particles placed between heights ``bottom`` and ``top`` have landed: the
    time of a free fall over that height (none without gravity), at most half the run."""
    if scene.gravity <= 0:
        return 0
    fall = math.sqrt(2.0 * max(top - bottom, 0.0) / scene.gravity)
    return min(math.ceil(fall / scene.dt), scene.steps // 2)


def check_ladder(skins: Sequence[float], d0: float, where: str = "--skins") -> tuple[float, ...]:
    """The skins as given, each refused as the scene key would be; an empty one refused."""
    if not skins:
        raise SceneError(where, "", "is empty: give at least one skin")
    for skin in skins:
        if not (math.isfinite(skin) and 0 < skin <= MAX_SKIN * d0):
            raise SceneError(where, skin, f"each skin must be a real in (0, {MAX_SKIN * d0:g}]")
    return tuple(dict.fromkeys(float(s) for s in skins))


def tune(
    scene: Scene,
    skins: Sequence[float] | None = None,
    steps: int = STEPS,
    rounds: int = ROUNDS,
    warmup: int | None = None,
    plugins: PluginManager | None = None,
    measure: Measure | None = None,
) -> Tuning:
    """Time ``steps`` steps at each skin (``LADDER`` times d0 by default, and the scene's own
    or the default skin as the baseline) from the scene's state after ``warmup`` steps
    (``warmup_steps`` by default), in ``rounds`` alternating rounds, with ``measure``
    (``timed`` by default: the wall clock)."""
    from .simulation import Simulation

    for option, value in (("--steps", steps), ("--rounds", rounds)):
        if value < 1:
            raise SceneError(option, value, "must be >= 1")
    plugins = plugins or default_manager()
    d0 = scene.d0
    own = scene.table("neighbours")["skin"]
    baseline = DEFAULT_SKIN * d0 if own == AUTO else float(own)
    ladder = check_ladder([s * d0 for s in LADDER] if skins is None else skins, d0)
    ladder = tuple(sorted({*ladder, baseline}))
    quiet = scene.with_overrides(observers={}, **{"neighbours.skin": baseline})
    sim = Simulation(quiet, plugins)
    if warmup is None:
        pos = sim.state.pos
        warmup = warmup_steps(quiet, float(pos.imag.max()), float(pos.imag.min()))
    if warmup:
        sim.run(warmup)
    else:
        sim.start()  # a checkpoint is of a started run
    if sim.state.n_alive == 0:
        raise SceneError("--warmup", warmup, "no particles are left by then: give fewer steps")
    blob = sim.checkpoint()
    best: dict[float, Trial] = {}
    for r in range(rounds):
        for skin in ladder if r % 2 == 0 else ladder[::-1]:
            trial = _trial(blob, skin, steps, plugins, measure or timed)
            if skin not in best or trial.seconds < best[skin].seconds:
                best[skin] = trial
    return Tuning(tuple(best[s] for s in ladder), baseline, warmup, rounds)


def _trial(blob: bytes, skin: float, steps: int, plugins: PluginManager, measure: Measure) -> Trial:
    """``steps`` steps of the checkpointed state at ``skin``, its list first rebuilt at that
    skin (one step, off the clock)."""
    from .simulation import Simulation

    meta, arrays = checkpoint.read(blob)
    meta["scene"]["neighbours"]["skin"] = skin
    sim = Simulation.from_checkpoint(checkpoint.pack(meta, arrays), plugins)
    sim.engine.neighbours.invalidate()
    sim.run(1)
    rebuilds, start = sim.engine.neighbours.rebuilds, sim.state.n_alive
    seconds = measure(sim, steps)
    pairs = sum(len(group) for group in sim.engine.contact_groups)
    return Trial(
        skin,
        seconds,
        steps,
        sim.engine.neighbours.rebuilds - rebuilds,
        pairs,
        0.5 * (start + sim.state.n_alive),
    )


def resolve(scene: Scene, plugins: PluginManager | None = None) -> tuple[Scene, Tuning | None]:
    """``scene`` as it is, or, where its skin is "auto", with the skin ``tune`` chooses (at
    its defaults) and the tuning that chose it."""
    if scene.table("neighbours")["skin"] != AUTO:
        return scene, None
    tuning = tune(scene, plugins=plugins)
    return scene.with_overrides(**{"neighbours.skin": tuning.best.skin}), tuning
