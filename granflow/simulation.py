"""The simulation users and plugins call: a scene's run, put together from its parts.

``system`` (``granflow.system``) holds the walls, the particles and the generator; ``engine``
(``granflow.engine``) does the steps; a ``Run`` (``granflow.run``) drives it: the step
counter, the triggers, the events, the stability checks, the sources and observers, the
summary. ``Simulation`` builds the three from a scene (or restores them from a checkpoint)
and delegates to them; what is not here is read from the parts.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import checkpoint, tune
from .engine import Engine
from .errors import SceneError
from .events import Event
from .interfaces import Controller, Observer, Source
from .plugins import PluginManager, default_manager
from .resume import physics_changes
from .run import Run
from .scene import Scene
from .scene_keys import AUTO
from .stability import Preflight
from .state import ParticleState
from .system import System
from .tune import Tuning


class Simulation:
    """A running scene: its ``system``, its ``engine`` and the run that drives them.

    ``Simulation(scene)`` builds the scene at step 0 (explicit particles are refused if they
    start overlapping, ``granflow.overlaps``); ``from_checkpoint`` continues a run;
    ``from_system`` runs a system built or restored by hand. ``observers`` join the scene's
    own; ``placing(placed, total)`` hears of a long placement's progress."""

    def __init__(
        self,
        scene: Scene,
        plugins: PluginManager | None = None,
        observers: list[Observer] | None = None,
        output_dir: Path | None = None,
        placing: Callable[[int, int], None] | None = None,
    ) -> None:
        plugins = plugins or default_manager()
        self.skin_tuning: Tuning | None = None
        if scene.table("neighbours")["skin"] == AUTO:  # measured first, on copies of its own
            scene, self.skin_tuning = tune.resolve(scene, plugins)
        self._assemble(System.build(scene, plugins, placing), plugins, observers, output_dir)

    def _assemble(
        self,
        system: System,
        plugins: PluginManager,
        observers: list[Observer] | None,
        output_dir: Path | None,
    ) -> None:
        if system.scene.table("neighbours")["skin"] == AUTO:
            raise SceneError(
                "neighbours.skin", AUTO, "is chosen by Simulation(scene), not for a given system"
            )
        self.scene = system.scene
        self.plugins = plugins
        self.output_dir = None if output_dir is None else Path(output_dir)
        self.system = system
        self.engine = Engine(system, plugins)
        self._run = Run(system, self.engine, plugins, list(observers or []), host=self)
        self._run.bind()

    @classmethod
    def from_system(
        cls,
        system: System,
        plugins: PluginManager | None = None,
        observers: list[Observer] | None = None,
        output_dir: Path | None = None,
    ) -> Simulation:
        """A simulation of ``system`` (``System.build`` or ``System.restore``) at step 0."""
        sim = cls.__new__(cls)
        sim.skin_tuning = None
        sim._assemble(system, plugins or default_manager(), observers, output_dir)
        return sim

    @classmethod
    def from_checkpoint(
        cls,
        blob: bytes,
        plugins: PluginManager | None = None,
        observers: list[Observer] | None = None,
        output_dir: Path | None = None,
        scene: Scene | None = None,
    ) -> Simulation:
        """A simulation continuing from ``blob``, with the checkpoint's scene or with
        ``scene``, which may differ from it only in its observers and its step count.
        Nothing is placed: the walls are drawn again, the particles come from the blob."""
        meta, arrays = checkpoint.read(blob)
        recorded = Scene(meta["scene"])
        plugins = plugins or default_manager()
        if scene is not None:
            changed = physics_changes(recorded, scene, plugins)
            if changed:
                raise SceneError(
                    "--resume",
                    changed[0],
                    "cannot change the physics of a recorded run (a resumed run may change "
                    "its observers, its steps, its threads and what else is declared so)",
                )
        system = checkpoint.restore_system(scene or recorded, plugins, meta, arrays)
        sim = cls.from_system(system, plugins, observers, output_dir)
        checkpoint.restore(sim.engine, sim._run, meta, arrays)
        return sim

    def checkpoint(self) -> bytes:
        """Everything needed to continue this run bit for bit (see ``granflow.checkpoint``)."""
        return checkpoint.capture(self.scene, self.system, self.engine, self._run)

    # -- reading ---------------------------------------------------------------------------------
    @property
    def state(self) -> ParticleState:
        """The particles (and the wall discs in the first slots of the combined buffers)."""
        return self.system.state

    @property
    def step(self) -> int:
        """Steps done."""
        return self._run.step

    @property
    def time(self) -> float:
        """Simulated time in the scene's units (step * dt)."""
        return self._run.time

    @property
    def dt(self) -> float:
        """The time step."""
        return self.scene.dt

    @property
    def preflight(self) -> Preflight:
        """The pre-flight stability estimate of the run's start."""
        return self._run.checks.preflight

    @property
    def event_counts(self) -> Counter[str]:
        """Events so far by type (particles for insertions and discharges)."""
        return self._run.events.counts

    @property
    def resumed(self) -> bool:
        """True for a run continued from a checkpoint."""
        return self._run.resumed

    @property
    def sources(self) -> list[Source]:
        """The sources and sinks, in the scene's order."""
        return self._run.operations.sources

    @property
    def controllers(self) -> list[Controller]:
        """The controllers, in the scene's order."""
        return self._run.operations.controllers

    @property
    def observers(self) -> list[Observer]:
        """The observers: the scene's, then those handed over in Python (append to add)."""
        return self._run.operations.observers

    # -- what plugins ask (observers only read, publish and note) ------------------------------
    def insert(
        self, pos: np.ndarray, diam: np.ndarray, vel: np.ndarray | None = None
    ) -> np.ndarray:
        """Insert particles now (the caller guarantees no overlap); returns their ids."""
        return self._run.insert(pos, diam, vel)

    def discharge(self, index: np.ndarray, reason: str = "outlet") -> np.ndarray:
        """Take particles (by index into ``state``) out of play; returns their ids."""
        return self._run.discharge(index, reason)

    def kick(self, index: np.ndarray, dv: complex | np.ndarray) -> None:
        """Add the velocity ``dv`` (complex, x + iy: one for all or one each) to particles
        ``index`` (into ``state``), as a blow of air through an outlet does; the energy
        balance counts the work."""
        self._run.kick(index, dv)

    def add_wall_segments(self, tag: str, a: ArrayLike, b: ArrayLike, friction: bool) -> None:
        """Add exact line walls under ``tag`` (for example a gate across an outlet)."""
        self._run.add_wall_segments(tag, a, b, friction)

    def remove_wall_segments(self, tag: str) -> None:
        """Remove the line walls added under ``tag``."""
        self._run.remove_wall_segments(tag)

    def emit(self, kind: str, ids: np.ndarray | None = None, **data: Any) -> Event:
        """An event of the run, handed to its sources, controllers and observers (refused
        from an observer). Insertions and discharges also extend the log that
        ``state_sha256`` covers."""
        return self._run.emit(kind, ids, **data)

    def note(self, kind: str, **data: Any) -> Event:
        """An event about the run rather than of it (a checkpoint written): delivered like
        any other but without an id or a count, so recording a run changes none of its own."""
        return self._run.note(kind, **data)

    def publish(self, topic: str, values: dict[str, Any]) -> None:
        """Hand a measurement (name -> number or array) to every observer, so that recorders
        can keep what other observers measure."""
        self._run.operations.publish(topic, values)

    def stop(self, reason: str) -> None:
        """End the run early, after the step now being serviced (a controller that has seen
        all there is to see, such as a jam); ``run`` then advances no further and the
        summary gives ``reason`` as ``stopped``."""
        self._run.stop(reason)

    # -- the run -----------------------------------------------------------------------------
    def check_preflight(self) -> None:
        """Refuse (InstabilityError) or warn as ``stability.preflight`` says, before anything
        runs or is written."""
        self._run.checks.check_preflight()

    def start(self) -> None:
        """Pre-flight check, forces at t = 0, and the run-started notifications."""
        self._run.start()

    def run(self, steps: int | None = None) -> None:
        """Advance ``steps`` steps (the scene's count when None), or fewer if ``stop`` is
        called."""
        self._run.run(steps)

    def finish(self) -> dict[str, Any]:
        """End the run: final stability check, run-ended notifications; returns the summary."""
        return self._run.finish() | self._tuned()

    def summary(self) -> dict[str, Any]:
        """What ``summary.json`` holds; computable at any time."""
        return self._run.summary() | self._tuned()

    def _tuned(self) -> dict[str, Any]:
        """The tuning that chose the skin ("auto"), for the summary."""
        return {} if self.skin_tuning is None else {"skin_tuning": self.skin_tuning.to_dict()}

    def summary_rate(self) -> float:
        """Particle-steps per second of wall time so far."""
        return self._run.summary_rate()

    def state_sha256(self) -> str:
        """Hash of the particles in play (ids, positions, velocities) and of the run's log of
        insertions and discharges: two runs that end empty still differ by how they got there."""
        return self._run.state_sha256()
