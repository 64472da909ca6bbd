"""The run: what drives an engine from its start to its end.

It owns the step counter, the event log (``granflow.events``), the stability checks
(``granflow.checks``) and the plugins it services (``granflow.operations``), and counts the
wall time for the summary. The loop jumps from one step some trigger names to the next and
lets the engine do the steps between, so sources, observers and checks cost nothing there;
an observer due at every step is called after each of them, with nothing else asked.
"""

from __future__ import annotations

import hashlib
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from . import __version__, events
from .bits import platform_key
from .checks import StabilityChecks
from .engine import Engine
from .errors import GranflowError, PluginError
from .events import Event, EventLog
from .interfaces import Observer
from .operations import Operations
from .plugins import PluginManager
from .system import System

if TYPE_CHECKING:
    from .simulation import Simulation


class Run:
    """Drives ``engine`` over ``system``: the step, the events, the checks, the plugins and
    the summary. Plugins are handed ``host``, the simulation users see; what changes the
    run (events, a stop, particles, walls) is refused while an observer's hook runs."""

    def __init__(
        self,
        system: System,
        engine: Engine,
        plugins: PluginManager,
        observers: list[Observer],
        host: Simulation,
    ) -> None:
        self.system, self.engine, self.scene = system, engine, system.scene
        self.step = 0
        self.stopped: str | None = None  # why the run ended before its steps (``stop``)
        self.resumed = False
        self.checks = StabilityChecks(system, engine)
        self.operations = Operations(self.scene, plugins, observers, host)
        self.events = EventLog(self.operations.deliver)
        self._started = False
        self._finished: dict[str, Any] | None = None
        self._wall_time = 0.0
        self._run_tick: float | None = None
        self._particle_steps = 0.0
        self._alive: int | None = None  # particles in play, counted when none came or went
        self._check_due = 0  # the next step the stability checks run at

    def bind(self) -> None:
        """Bind the plugins to the simulation (once the engine has its walls)."""
        self.operations.bind()

    @property
    def time(self) -> float:
        """Simulated time in the scene's units (step * dt)."""
        return self.step * self.engine.dt

    # -- what sources and controllers ask of the run ------------------------------------------
    def _refuse_observer(self, what: str) -> None:
        """Observers read the run and never change it: refuse ``what`` from one."""
        observer = self.operations.reading
        if observer is not None:
            cls = type(observer)
            raise PluginError(
                f"observer {cls.__module__}.{cls.__qualname__} cannot {what}: observers read "
                "the run and never change it (a Controller emits events and stops runs, a "
                "Source inserts and removes particles)"
            )

    def insert(
        self, pos: np.ndarray, diam: np.ndarray, vel: np.ndarray | None = None
    ) -> np.ndarray:
        """Insert particles now (the caller guarantees no overlap); returns their ids."""
        self._refuse_observer("insert particles")
        a = self.system.state.n
        diam = np.asarray(diam)
        ids = self.engine.insert(np.asarray(pos), diam, self.system.masses(diam), vel)
        self._alive = None
        self.checks.transfer(np.arange(a, self.system.state.n), 1.0)  # their energy
        self._emit(events.INSERTED, ids)
        return ids

    def discharge(self, index: np.ndarray, reason: str = "outlet") -> np.ndarray:
        """Take particles (by index into the state) out of play; returns their ids."""
        self._refuse_observer("discharge particles")
        s = self.system.state
        rows = np.asarray(index, np.intp)
        rows = rows[s.alive[rows]]
        if len(rows) == 0:
            return np.empty(0, np.int64)
        ids = s.ids[rows].copy()
        self.checks.transfer(rows, -1.0)  # they take their energy with them
        self.engine.park(rows, ids)
        self._alive = None
        self._emit(events.DISCHARGED, ids, reason=reason)
        return ids

    def kick(self, index: np.ndarray, dv: complex | np.ndarray) -> None:
        """Add ``dv`` to the velocity of particles ``index`` (into the state): work done on
        them from outside, which the energy balance counts."""
        self._refuse_observer("kick particles")
        rows = np.asarray(index, np.intp)
        self.checks.transfer(rows, -1.0)  # their energy before the kick leaves the balance
        self.system.state.vel[rows] += dv
        self.checks.transfer(rows, 1.0)  # and comes back with the kick's share

    def add_wall_segments(self, tag: str, a: ArrayLike, b: ArrayLike, friction: bool) -> None:
        """Add exact line walls under ``tag`` (a gate across an outlet)."""
        self._refuse_observer("change the walls")
        self.engine.add_wall_segments(tag, a, b, friction)

    def remove_wall_segments(self, tag: str) -> None:
        """Remove the line walls added under ``tag``."""
        self._refuse_observer("change the walls")
        self.engine.remove_wall_segments(tag)

    def emit(self, kind: str, ids: np.ndarray | None = None, **data: Any) -> Event:
        """An event of the run, now."""
        self._refuse_observer(f"emit {kind!r}")
        return self._emit(kind, ids, **data)

    def _emit(self, kind: str, ids: np.ndarray | None = None, **data: Any) -> Event:
        return self.events.emit(kind, self.step, self.time, ids, data)

    def note(self, kind: str, **data: Any) -> Event:
        """An event about the run rather than of it, now."""
        return self.events.note(kind, self.step, self.time, data)

    def stop(self, reason: str) -> None:
        """End the run early, after the step now being serviced."""
        self._refuse_observer("stop the run")
        if self.stopped is None:
            self.stopped = reason
            self._emit(events.RUN_STOPPED, reason=reason)

    # -- the loop ----------------------------------------------------------------------------
    def start(self) -> None:
        """Pre-flight check, forces at the first step, and the run-started notifications."""
        if self._started:
            return
        self.checks.check_preflight()
        self._started = True
        if not self.resumed:  # a restored run already has its lists and forces
            self.engine.prime()
        self.operations.start()
        self._emit(events.RUN_STARTED, resumed=self.resumed)
        self._plan(self.step)
        self._service(self.resumed)

    def run(self, steps: int | None = None) -> None:
        """Advance ``steps`` steps (the scene's count when None), or fewer if stopped."""
        if self._finished is not None:
            raise RuntimeError("this simulation has finished")
        self.start()
        end = self.step + (self.scene.steps if steps is None else int(steps))
        self._plan(self.step + 1)
        self._run_tick = time.perf_counter()
        operations, advance = self.operations, self.engine.advance
        try:
            while self.step < end and self.stopped is None:
                target = min(end, self._check_due, operations.next_due)
                if self._alive is None:
                    self._alive = self.system.state.n_alive
                self._particle_steps += (target - self.step) * self._alive
                if operations.every_step:  # the steps before target: only they are due
                    for _ in range(target - self.step - 1):
                        advance(1)
                        self.step += 1
                        operations.observe_every_step()
                advance(target - self.step)
                self.step = target
                self._service()
        finally:
            self._wall_time += time.perf_counter() - self._run_tick
            self._run_tick = None

    def _plan(self, step: int) -> None:
        """Ask every trigger for its first step from ``step`` on."""
        self._check_due = self.checks.trigger.next_step(step)
        self._alive = None  # counted again: particles may have come or gone in between
        self.operations.plan(step)

    def _service(self, resumed: bool = False) -> None:
        """The checks and plugins due now. A resumed run's first step was serviced before its
        checkpoint: only the observers that start anew see it again."""
        step = self.step
        if step == self._check_due:
            self._check_due = self.checks.trigger.next_step(step + 1)
            if not resumed:
                self.checks.check(step)
        self.operations.service(step, resumed)

    def finish(self) -> dict[str, Any]:
        """End the run: final stability check, run-ended notifications; returns the summary."""
        if self._finished is None:
            self.start()
            self.checks.check(self.step)
            self._emit(events.RUN_ENDED)
            summary = self.summary()
            self.operations.end(summary)
            self._finished = summary
        return self._finished

    # -- the summary -------------------------------------------------------------------------
    def summary_rate(self) -> float:
        """Particle-steps per second of wall time so far."""
        elapsed = self._wall_time
        if self._run_tick is not None:
            elapsed += time.perf_counter() - self._run_tick
        return self._particle_steps / elapsed if elapsed > 0 else 0.0

    def state_sha256(self) -> str:
        """Hash of the particles in play (ids, positions, velocities) and of the run's log of
        insertions and discharges: two runs that end empty still differ by how they got there."""
        state = self.system.state.sha256()
        return hashlib.sha256(f"{state} {self.events.digest}".encode()).hexdigest()

    def summary(self) -> dict[str, Any]:
        """What ``summary.json`` holds; computable at any time."""
        scene, counts = self.scene, self.events.counts
        return {
            "granflow_version": __version__,
            "scene": scene.name,
            "units": scene.units,
            "seed": scene.seed,
            "steps": self.step,
            "dt": scene.dt,
            "simulated_time": self.time,
            "wall_time_s": self._wall_time,
            "particle_steps_per_s": self.summary_rate(),
            "particles_remaining": self.system.state.n_alive,
            "particles_discharged": counts[events.DISCHARGED],
            "particles_inserted": counts[events.INSERTED],
            "max_overlap_ratio": self.checks.largest_overlap(),
            "outlet_gap": self.system.outlet_gap,
            "neighbour_skin": self.engine.neighbours.skin,
            "neighbour_rebuilds": self.engine.neighbours.rebuilds,
            "integrator": scene.table("integrator")["name"],
            "force_laws": [type(law).__name__ for law in self.engine.force_laws],
            "state_sha256": self.state_sha256(),
            "platform": platform_key(),  # whose bits state_sha256 holds
        } | ({"stopped": self.stopped} if self.stopped else {})

    # -- checkpoints -------------------------------------------------------------------------
    def checkpoint_state(self) -> dict[str, Any]:
        """The run's own part of a checkpoint: the step and why it stopped, if it did; the
        events, the checks and the plugins hand their own. A run that has not started has
        no forces or lists to continue from."""
        if not self._started:
            raise GranflowError("a run is checkpointed once it has started (start or run)")
        return {"step": self.step, "stopped": self.stopped}

    def restore_state(self, saved: dict[str, Any]) -> None:
        """Inverse of ``checkpoint_state``; the run then continues as a resumed one."""
        self.step = int(saved["step"])
        self.stopped = saved["stopped"]
        self.resumed = True
