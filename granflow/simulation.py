"""The simulation: builds what a scene asks for and runs the step loop.

One step is: integrator.before_forces, a neighbour-list rebuild if some particle moved more
than half the skin (or particles were inserted), contact geometry and force laws per contact
group, integrator.after_forces. Sources, observers and stability checks run only at the steps
their triggers name; the loop jumps from one such step to the next, so they cost nothing in
between.
"""

from __future__ import annotations

import hashlib
import math
import time
import warnings
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__, checkpoint, events
from .bits import platform_key
from .build import build, draw_diameters, masses
from .contacts import ContactBatch, LineContacts, PairContacts
from .energy import EnergyBudget
from .errors import InstabilityError, SceneError
from .events import Event
from .interfaces import Integrator, Observer, Source
from .neighbours import SORT_FROM, NeighbourList
from .numbers import apart
from .plugins import PluginManager, default_manager
from .scene import Scene
from .stability import LIMIT_MARGIN, Preflight, estimate
from .threads import THREAD_FROM, ChunkPool
from .triggers import Periodic

_PARK_Y = -1.0e9  # discharged particles wait here, out of reach, until the next rebuild


def _physics_changes(recorded: Scene, scene: Scene) -> list[str]:
    """Dotted keys in which ``scene`` differs from ``recorded`` outside observers and steps."""

    def flat(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in data.items():
            if isinstance(value, dict):
                out.update(flat(value, f"{prefix}{key}."))
            else:
                out[f"{prefix}{key}"] = value
        return out

    free = ("observers.", "scene.steps", "numerics.threads", "numerics.thread_from")
    a, b = flat(recorded.data), flat(scene.data)
    keys = sorted(set(a) | set(b))
    return [k for k in keys if not k.startswith(free) and a.get(k) != b.get(k)]


def _ids(ids: np.ndarray | None) -> np.ndarray:
    return np.empty(0, np.int64) if ids is None else np.asarray(ids, np.int64)


class Simulation:
    """A running scene: state, contacts, plugins, step counter and event stream.

    ``check_start`` refuses explicit particles that start overlapping (``granflow.overlaps``);
    a run resumed from a checkpoint is built without it, as it does not start at step 0."""

    def __init__(
        self,
        scene: Scene,
        plugins: PluginManager | None = None,
        observers: list[Observer] | None = None,
        output_dir: Path | None = None,
        placing: Callable[[int, int], None] | None = None,
        check_start: bool = True,
    ) -> None:
        self.scene = scene
        self.output_dir = None if output_dir is None else Path(output_dir)
        self.plugins = plugins or default_manager()
        self.rng = np.random.default_rng(scene.seed)
        self.dt = scene.dt
        self.step = 0
        self.gravity = complex(0.0, -scene.gravity)
        self.event_counts: Counter[str] = Counter()
        self._next_event_id = 0
        self.log_digest = hashlib.sha256().hexdigest()  # chained over insertions, discharges
        self._started = False
        self._preflight_checked = False
        self._finished: dict[str, Any] | None = None
        self.stopped: str | None = None  # why the run ended before its steps (``stop``)
        self._resumed = False
        self._wall_time = 0.0
        self._run_tick: float | None = None
        self._particle_steps = 0.0
        self.max_overlap = 0.0
        self._window_overlap = 0.0
        self._energy: EnergyBudget | None = None  # taken at the first stability check
        nl = scene.table("neighbours")
        self.neighbours = NeighbourList(float(nl["skin"]), int(nl.get("sort_from", SORT_FROM)))

        built = build(scene, self.plugins, self.rng, placing, check_start)
        self.hopper, self.walls, self.outlet_gap = built.hopper, built.walls, built.outlet_gap
        self.state, self.mean_diameter = built.state, built.mean_diameter
        self.force_laws = built.force_laws
        history = tuple(dict.fromkeys(c for law in self.force_laws for c in law.history))
        numerics = scene.table("numerics")
        self.precision = str(numerics.get("dtype", "float64"))
        self.pairs = PairContacts(
            self.state, self.walls.disc_friction, history, self.dt, self.precision
        )
        self.lines: LineContacts | None = None
        self._line_segments: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        if len(self.walls.seg_a):
            self._line_segments["walls"] = (
                self.walls.seg_a,
                self.walls.seg_b,
                self.walls.seg_friction,
            )
        self._history = history
        self._sync_lines()
        self.integrator: Integrator = built.integrator
        self.integrator.bind(self.state, self.dt)
        self.sources: list[Source] = built.sources
        self.observers: list[Observer] = built.observers + list(observers or [])
        st = scene.table("stability")
        self._check_trigger = Periodic(int(st["check_every"]))
        self._max_overlap_allowed = float(st["max_overlap"]) * self.mean_diameter
        self.preflight = self._preflight()
        self._energy_checked = all(law.passive for law in self.force_laws)
        # Past half the skin per step the neighbour list can miss contacts: a dt problem
        # whatever made the particle fast (a long fall is as good a reason as any).
        self._speed_limit = 0.5 * self.neighbours.skin / self.dt
        for source in self.sources:
            source.bind(self)
        for observer in self.observers:
            observer.bind(self)
        self.neighbours.invalidate()
        threads = int(numerics.get("threads", 1))
        self._pool = (
            ChunkPool(threads, int(numerics.get("thread_from", THREAD_FROM)))
            if threads > 1
            else None
        )

    # -- building -------------------------------------------------------------------------
    def mass_of(self, diameters: np.ndarray) -> np.ndarray:
        """Masses by the scene's mass law (for particles a source inserts)."""
        return masses(self.scene, diameters)

    def draw_diameters(self, count: int) -> np.ndarray:
        """Diameters from the scene's distribution, drawn from the run's generator."""
        return draw_diameters(self.scene, self.rng, count)

    def _preflight(self) -> Preflight:
        s = self.state
        span = 0.0
        segment_ys = [np.concatenate((a, b)).imag for a, b, _ in self._line_segments.values()]
        ys = np.concatenate((s.pos.imag, s.pos_all[: s.n_walls].imag, *segment_ys))
        if len(ys):
            span = float(ys.max() - ys.min())
        speed = math.sqrt(2.0 * self.scene.gravity * span) + float(np.abs(s.vel).max(initial=0.0))
        speed = max(speed, 1e-6)
        m_min = float(s.mass.min(initial=self.mass_of(np.array([self.scene.d0]))[0]))
        return estimate(self.force_laws, self.integrator, self.dt, 0.5 * m_min, speed)

    # -- walls that come and go (gates) ------------------------------------------------------
    def add_wall_segments(self, tag: str, a: np.ndarray, b: np.ndarray, friction: bool) -> None:
        """Add exact line walls under ``tag`` (for example a gate across an outlet)."""
        a = np.atleast_1d(np.asarray(a, np.complex128))
        b = np.atleast_1d(np.asarray(b, np.complex128))
        self._line_segments[tag] = (a, b, np.full(len(a), 1.0 if friction else 0.0))
        self._sync_lines()

    def remove_wall_segments(self, tag: str) -> None:
        """Remove the line walls added under ``tag``."""
        self._line_segments.pop(tag, None)
        self._sync_lines()

    def _sync_lines(self) -> None:
        if not self._line_segments:
            self.lines = None
        else:
            a, b, f = (
                np.concatenate(parts) for parts in zip(*self._line_segments.values(), strict=True)
            )
            if self.lines is None:
                self.lines = LineContacts(
                    a, b, f, self.scene.d0, self._history, self.dt, self.precision
                )
            else:
                self.lines.set_segments(a, b, f)
        self.neighbours.invalidate()

    @property
    def line_walls(self) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The exact line walls present now, by tag: arrays (a, b, friction)."""
        return dict(self._line_segments)

    @property
    def contact_groups(self) -> list[ContactBatch]:
        """The contact groups the step loop evaluates."""
        return [self.pairs] if self.lines is None else [self.pairs, self.lines]

    # -- particles that come and go ------------------------------------------------------------
    def insert(
        self, pos: np.ndarray, diam: np.ndarray, vel: np.ndarray | None = None
    ) -> np.ndarray:
        """Insert particles now (the caller guarantees no overlap); returns their ids."""
        a = self.state.n
        ids = self.state.insert(np.asarray(pos), np.asarray(diam), self.mass_of(diam), vel)
        self.state.acc[a:] = self.gravity
        if self._energy is not None:  # they bring their kinetic and potential energy
            self._energy.transfer(self.state, np.arange(a, self.state.n), self.scene.gravity, 1.0)
        self.neighbours.invalidate()
        self.emit(events.INSERTED, ids)
        return ids

    def discharge(self, index: np.ndarray, reason: str = "outlet") -> np.ndarray:
        """Take particles (by index into ``state``) out of play; returns their ids."""
        s = self.state
        index = np.asarray(index, np.intp)
        index = index[s.alive[index]]
        if len(index) == 0:
            return np.empty(0, np.int64)
        ids = s.ids[index].copy()
        if self._energy is not None:  # they take theirs
            self._energy.transfer(s, index, self.scene.gravity, -1.0)
        s.alive[index] = False
        s.pos[index] = 3.0 * self.scene.d0 * ids + 1j * _PARK_Y
        s.vel[index] = 0.0
        self.neighbours.parked(s, index)
        self.emit(events.DISCHARGED, ids, reason=reason)
        return ids

    def emit(self, kind: str, ids: np.ndarray | None = None, **data: Any) -> Event:
        """Create an event of the run and hand it to sources, observers and the plugin hook.
        Insertions and discharges also extend ``log_digest``, which ``state_sha256`` covers."""
        event = Event(self._next_event_id, kind, self.step, self.time, _ids(ids), data)
        self._next_event_id += 1
        self.event_counts[kind] += len(event.ids) if len(event.ids) else 1
        if kind in (events.INSERTED, events.DISCHARGED):
            link = f"{self.log_digest} {kind} {self.step} ".encode() + event.ids.tobytes()
            self.log_digest = hashlib.sha256(link).hexdigest()
        self._deliver(event)
        return event

    def note(self, kind: str, **data: Any) -> Event:
        """An event about the run rather than of it (a checkpoint written): delivered like
        any other but without an id or a count, so recording a run changes none of its own."""
        event = Event(None, kind, self.step, self.time, _ids(None), data)
        self._deliver(event)
        return event

    def _deliver(self, event: Event) -> None:
        for source in self.sources:
            source.on_event(self, event)
        for observer in self.observers:
            observer.on_event(self, event)

    def publish(self, topic: str, values: dict[str, Any]) -> None:
        """Hand a measurement (name -> number or array) to every observer, so that recorders
        can keep what other observers measure."""
        for observer in self.observers:
            observer.on_publish(self, topic, values)

    # -- the step loop --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time in the scene's units (step * dt)."""
        return self.step * self.dt

    def check_preflight(self) -> None:
        """Refuse (InstabilityError) or warn as ``stability.preflight`` says, before anything
        runs or is written."""
        if self._preflight_checked:
            return
        self._preflight_checked = True
        pf = self.preflight
        mode = self.scene.table("stability")["preflight"]
        if pf.fatal and mode == "refuse":
            raise InstabilityError(0, pf.fatal, pf.suggested_dt, pf.suggested_basis, self.dt)
        if mode != "off":
            for message in pf.warnings + ([pf.fatal] if pf.fatal else []):
                warnings.warn(message, RuntimeWarning, stacklevel=2)

    def start(self) -> None:
        """Pre-flight check, forces at t = 0, and the run-started notifications."""
        if self._started:
            return
        self.check_preflight()
        self._started = True
        if not self._resumed:  # a restored run already has its lists and forces
            self.neighbours.rebuild(self.state, self.contact_groups)
            self._compute_forces()
        for observer in self.observers:
            observer.start(self)
        self.emit(events.RUN_STARTED, resumed=self._resumed)
        self._service(sources=not self._resumed)

    def stop(self, reason: str) -> None:
        """End the run early, after the step now being serviced (an observer that has seen
        all there is to see, such as a jam); ``run`` then advances no further and the summary
        gives ``reason`` as ``stopped``."""
        if self.stopped is None:
            self.stopped = reason
            self.emit(events.RUN_STOPPED, reason=reason)

    def run(self, steps: int | None = None) -> None:
        """Advance ``steps`` steps (the scene's count when None), or fewer if ``stop`` is
        called."""
        if self._finished is not None:
            raise RuntimeError("this simulation has finished")
        self.start()
        end = self.step + (self.scene.steps if steps is None else int(steps))
        self._run_tick = time.perf_counter()
        try:
            while self.step < end and self.stopped is None:
                target = min(end, self._next_due())
                self._advance(target - self.step)
                self._service()
        finally:
            self._wall_time += time.perf_counter() - self._run_tick
            self._run_tick = None

    def _advance(self, k: int) -> None:
        state, dt, integrator, neighbours = self.state, self.dt, self.integrator, self.neighbours
        self._particle_steps += k * state.n_alive
        for _ in range(k):
            integrator.before_forces(state, dt)
            if neighbours.needs_rebuild(state):
                neighbours.rebuild(state, self.contact_groups)
            self._compute_forces()
            integrator.after_forces(state, dt)
        self.step += k

    def _compute_forces(self) -> None:
        state = self.state
        total = None
        for group in self.contact_groups:
            if group.size == 0:
                continue
            if self._pool is not None and self._pool.takes(group):
                peak, f = self._pool.forces(group, state, self.force_laws)
            else:
                group.update(state)
                group.apply_laws(self.force_laws)
                peak = float(group.xi.max())  # a Python float whatever the precision
                f = group.forces_on_particles()
            if peak > self._window_overlap:
                self._window_overlap = peak
            total = f if total is None else total + f
        if total is None:
            state.acc[:] = self.gravity
        else:
            np.multiply(total, state.inv_mass, out=state.acc)
            state.acc += self.gravity

    def _next_due(self) -> int:
        nxt = self.step + 1
        candidates = [self._check_trigger.next_step(nxt)]
        for item in (*self.sources, *self.observers):
            if item.trigger is not None:
                candidates.append(item.trigger.next_step(nxt))
        due = [c for c in candidates if c is not None]
        return min(due) if due else 2**62

    def _service(self, sources: bool = True) -> None:
        step = self.step
        if sources and self._check_trigger(step):
            self._check_stability()
        for source in self.sources if sources else ():
            if source.trigger is not None and source.trigger(step):
                source.apply(self)
        for observer in self.observers:
            if observer.trigger is not None and observer.trigger(step):
                observer.observe(self)

    def _check_stability(self) -> None:
        self.max_overlap = max(self.max_overlap, self._window_overlap)
        window, self._window_overlap = self._window_overlap, 0.0
        s = self.state
        pf = self.preflight
        if pf.suggested_dt is not None and pf.suggested_dt < self.dt:
            suggestion, basis = pf.suggested_dt, pf.suggested_basis
        else:  # the estimate did not foresee this: it is no guide below the present dt
            suggestion, basis = 0.5 * self.dt, "half the present dt"
        if not (np.isfinite(s.pos).all() and np.isfinite(s.vel).all()):
            raise InstabilityError(
                self.step, "non-finite positions or velocities", suggestion, basis, self.dt
            )
        gain = self._energy_gain()
        if window > self._max_overlap_allowed:
            reached, limit = apart(
                window / self.mean_diameter, self._max_overlap_allowed / self.mean_diameter
            )
            overlap = f"overlap reached {reached} of a diameter (limit {limit})"
            if gain is not None and gain[0] <= gain[1]:  # sinking, not pumped: not dt
                raise InstabilityError(
                    self.step,
                    f"{overlap} while the particles gained no energy: the contacts are too "
                    "soft for the load, which no smaller dt cures (stiffen the normal force "
                    "law, or allow more with stability.max_overlap)",
                )
            raise InstabilityError(self.step, overlap, suggestion, basis, self.dt)
        self._check_energy(gain, suggestion, basis)
        self._check_speed()

    def _energy_gain(self) -> tuple[float, float] | None:
        """The energy the particles hold beyond what gravity, the sources and the contacts'
        stored energy account for, and its tolerance (``granflow.energy``); None at the
        first check, which takes the budget, and where some force law is not ``passive``."""
        if not self._energy_checked:
            return None
        if self._energy is None:
            self._energy = EnergyBudget.take(self.state, self.scene.gravity, self.contact_groups)
            return None
        return self._energy.gained(self.state, self.scene.gravity)

    def _check_energy(
        self, gain: tuple[float, float] | None, suggestion: float | None, basis: str
    ) -> None:
        """Stop a run whose particles hold more energy than the budget allows: the
        integration is adding energy, which a smaller dt cures."""
        if gain is None:
            return
        excess, tolerance = gain
        if excess > tolerance:
            gained, allowed = apart(excess, tolerance)
            raise InstabilityError(
                self.step,
                f"runaway energy: the particles hold {gained} more kinetic and potential "
                "energy than their start, the sources and the contacts' stored energy allow "
                f"(tolerance {allowed}): the integration is adding energy",
                suggestion,
                basis,
                self.dt,
            )

    def _check_speed(self) -> None:
        """Stop a particle that moves more than half the skin per step, with the dt that
        keeps it under that at its speed."""
        s = self.state
        speeds = np.abs(s.vel) * s.alive
        k = int(np.argmax(speeds)) if len(speeds) else 0
        speed = float(speeds[k]) if len(speeds) else 0.0
        if speed > self._speed_limit:
            half = 0.5 * self.neighbours.skin
            step, limit = apart(speed * self.dt, half)
            raise InstabilityError(
                self.step,
                f"particle {s.ids[k]} moves {step} per step (speed {speed:.3g}), more than "
                f"half the skin ({limit}): the neighbour list would miss its contacts",
                LIMIT_MARGIN * half / speed,
                f"half the skin per step at speed {speed:.3g}, less a "
                f"{100 * (1 - LIMIT_MARGIN):.0f} % margin",
                self.dt,
            )

    # -- checkpoints -------------------------------------------------------------------------
    def checkpoint(self) -> bytes:
        """Everything needed to continue this run bit for bit (see ``granflow.checkpoint``)."""
        return checkpoint.capture(self)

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
        ``scene``, which may differ from it only in its observers and its step count."""
        meta, arrays = checkpoint.read(blob)
        recorded = Scene(meta["scene"])
        if scene is not None:
            changed = _physics_changes(recorded, scene)
            if changed:
                raise SceneError(
                    "--resume",
                    changed[0],
                    "cannot change the physics of a recorded run "
                    "(only observers, steps and the output folder may change)",
                )
        # the run started long ago: its start was checked then, and is not its state now
        sim = cls(scene or recorded, plugins, observers, output_dir, check_start=False)
        checkpoint.restore(sim, meta, arrays)
        return sim

    def checkpoint_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """The run's own part of a checkpoint: step, overlaps, energy budget, event counters
        and log digest, the line walls present and the generator's state."""
        meta = {
            "step": self.step,
            "max_overlap": self.max_overlap,
            "window_overlap": self._window_overlap,
            "energy": None if self._energy is None else self._energy.to_dict(),
            "event_counts": dict(self.event_counts),
            "next_event_id": self._next_event_id,
            "log_digest": self.log_digest,
            "stopped": self.stopped,
            "line_tags": list(self._line_segments),
            "rng": self.rng.bit_generator.state,
        }
        arrays = {}
        for tag, (a, b, f) in self._line_segments.items():
            arrays[f"lines.{tag}.a"], arrays[f"lines.{tag}.b"], arrays[f"lines.{tag}.f"] = a, b, f
        return meta, arrays

    def restore_state(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``checkpoint_state``; the run then continues as a resumed one."""
        self._line_segments = {
            tag: (arrays[f"lines.{tag}.a"], arrays[f"lines.{tag}.b"], arrays[f"lines.{tag}.f"])
            for tag in meta["line_tags"]
        }
        self._sync_lines()
        self.step = int(meta["step"])
        self.stopped = meta.get("stopped")
        self.max_overlap = float(meta["max_overlap"])
        self._window_overlap = float(meta["window_overlap"])
        energy = meta.get("energy")  # absent from checkpoints made before the energy check
        self._energy = None if energy is None else EnergyBudget(**energy)
        lifecycle = (events.RUN_STARTED, events.RUN_ENDED)  # counted afresh by each segment
        self.event_counts.update(
            {k: v for k, v in meta["event_counts"].items() if k not in lifecycle}
        )
        self._next_event_id = int(meta["next_event_id"])
        self.log_digest = str(meta["log_digest"])
        self.rng.bit_generator.state = meta["rng"]
        self._resumed = True

    # -- the end -----------------------------------------------------------------------------
    def current_overlap(self) -> float:
        """The largest overlap among the contacts as of the last force evaluation."""
        return max(
            (float(g.xi.max()) for g in self.contact_groups if len(g.xi)),
            default=0.0,
        )

    def summary_rate(self) -> float:
        """Particle-steps per second of wall time so far."""
        elapsed = self._wall_time
        if self._run_tick is not None:
            elapsed += time.perf_counter() - self._run_tick
        return self._particle_steps / elapsed if elapsed > 0 else 0.0

    def summary(self) -> dict[str, Any]:
        """What ``summary.json`` holds; computable at any time."""
        max_overlap = max(self.max_overlap, self._window_overlap)
        return {
            "granflow_version": __version__,
            "scene": self.scene.name,
            "units": self.scene.units,
            "seed": self.scene.seed,
            "steps": self.step,
            "dt": self.dt,
            "simulated_time": self.time,
            "wall_time_s": self._wall_time,
            "particle_steps_per_s": self.summary_rate(),
            "particles_remaining": self.state.n_alive,
            "particles_discharged": self.event_counts[events.DISCHARGED],
            "particles_inserted": self.event_counts[events.INSERTED],
            "max_overlap_ratio": max_overlap / self.mean_diameter,
            "outlet_gap": self.outlet_gap,
            "neighbour_rebuilds": self.neighbours.rebuilds,
            "integrator": self.scene.table("integrator")["name"],
            "force_laws": [type(law).__name__ for law in self.force_laws],
            "state_sha256": self.state_sha256(),
            "platform": platform_key(),  # whose bits state_sha256 holds
        } | ({"stopped": self.stopped} if self.stopped else {})

    def state_sha256(self) -> str:
        """Hash of the particles in play (ids, positions, velocities) and of the run's log of
        insertions and discharges: two runs that end empty still differ by how they got there."""
        return hashlib.sha256(f"{self.state.sha256()} {self.log_digest}".encode()).hexdigest()

    def finish(self) -> dict[str, Any]:
        """End the run: final stability check, run-ended notifications; returns the summary."""
        if self._finished is None:
            self.start()
            self._check_stability()
            self.emit(events.RUN_ENDED)
            summary = self.summary()
            for observer in self.observers:
                observer.end(self, summary)
            self._finished = summary
        return self._finished
