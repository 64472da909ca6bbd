"""The step: what advances a system's particles, built once and applied k steps at a time.

The shape of JAX MD's init/apply pairs over a state the caller owns: ``Engine(system,
plugins)`` makes the neighbour list, the contact groups (free particles and wall discs; exact
line walls when there are any), the scene's force laws and its integrator; ``advance(k)``
does k steps, each: integrator.before_forces, a neighbour-list rebuild when the list says
so, contact geometry and force laws per group, the forces scattered onto the particles,
integrator.after_forces. With rotation (``granflow.rotation``) the integrator advances the
spins beside the velocities, the groups add the spin to the slip and the torques are summed
beside the forces; without, none of it runs. The engine counts no steps and knows no
events, sources or observers: the run that drives it (``granflow.run``) does.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .build import create_force_laws, create_integrator
from .contacts import ContactBatch, LineContacts, PairContacts
from .errors import SceneError
from .neighbours import SORT_FROM, NeighbourList
from .plugins import PluginManager
from .rotation import Rotation, angular_accelerations, torque_sums
from .system import System
from .threads import THREAD_FROM, ChunkPool

_PARK_Y = -1.0e9  # discharged particles wait here, out of reach, until the next rebuild

Segments = tuple[np.ndarray, np.ndarray, np.ndarray]  # a, b, friction of some line walls


class Engine:
    """The neighbour list, contact groups, force laws and integrator of a system, and the
    largest overlap the force evaluations have met since it was last taken
    (``take_window_overlap``)."""

    def __init__(self, system: System, plugins: PluginManager) -> None:
        scene = system.scene
        self.state = system.state
        self.dt = scene.dt
        self.d0 = scene.d0
        self.gravity = complex(0.0, -scene.gravity)
        nl = scene.table("neighbours")
        self.neighbours = NeighbourList(float(nl["skin"]), int(nl.get("sort_from", SORT_FROM)))
        self.force_laws = create_force_laws(scene, plugins)
        self._history = tuple(dict.fromkeys(c for law in self.force_laws for c in law.history))
        numerics = scene.table("numerics")
        self.precision = str(numerics.get("dtype", "float64"))
        self.rotation = Rotation.of(scene.data.get("rotation"))
        self.spin = self.rotation is not None  # read at every step: an attribute, not a property
        self.rolling = any(law.rolling for law in self.force_laws)
        if self.rolling and not self.spin:
            law = next(type(law).__name__ for law in self.force_laws if law.rolling)
            raise SceneError("rotation", None, f"{law} applies rolling torques: needs [rotation]")
        if self.rotation is not None:
            self.state.spin(self.rotation.factor)
        walls = system.walls
        self.pairs = PairContacts(
            self.state,
            walls.disc_friction,
            self._history,
            self.dt,
            self.precision,
            self.spin,
            self.rolling,
        )
        self.lines: LineContacts | None = None
        self._line_segments: dict[str, Segments] = {}
        if len(walls.seg_a):
            self._line_segments["walls"] = (walls.seg_a, walls.seg_b, walls.seg_friction)
        self._sync_lines()
        self.integrator = create_integrator(scene, plugins)
        if self.spin and not self.integrator.integrates_rotation:
            name = scene.table("integrator")["name"]
            raise SceneError("integrator.name", name, "does not integrate rotation ([rotation])")
        self.integrator.bind(self.state, self.dt)
        self.window_overlap = 0.0
        threads = int(numerics.get("threads", 1))
        self._pool = (
            ChunkPool(threads, int(numerics.get("thread_from", THREAD_FROM)))
            if threads > 1
            else None
        )

    # -- walls that come and go (gates) ------------------------------------------------------
    def add_wall_segments(self, tag: str, a: ArrayLike, b: ArrayLike, friction: bool) -> None:
        """Add exact line walls under ``tag`` (for example a gate across an outlet)."""
        ends_a = np.atleast_1d(np.asarray(a, np.complex128))
        ends_b = np.atleast_1d(np.asarray(b, np.complex128))
        self._line_segments[tag] = (ends_a, ends_b, np.full(len(ends_a), 1.0 if friction else 0.0))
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
                    a,
                    b,
                    f,
                    self.d0,
                    self._history,
                    self.dt,
                    self.precision,
                    self.spin,
                    self.rolling,
                )
            else:
                self.lines.set_segments(a, b, f)
        self.neighbours.invalidate()

    @property
    def line_walls(self) -> dict[str, Segments]:
        """The exact line walls present now, by tag: arrays (a, b, friction)."""
        return dict(self._line_segments)

    @property
    def contact_groups(self) -> list[ContactBatch]:
        """The contact groups the step evaluates."""
        return [self.pairs] if self.lines is None else [self.pairs, self.lines]

    def groups_by_name(self) -> dict[str, ContactBatch]:
        """The contact groups by the names a checkpoint keeps them under."""
        return {"pairs": self.pairs} | ({"lines": self.lines} if self.lines is not None else {})

    # -- particles that come and go ------------------------------------------------------------
    def insert(
        self, pos: np.ndarray, diam: np.ndarray, mass: np.ndarray, vel: np.ndarray | None
    ) -> np.ndarray:
        """Append particles (the caller guarantees no overlap) feeling gravity alone until
        the next force evaluation; returns their ids."""
        a = self.state.n
        ids = self.state.insert(pos, diam, mass, vel)
        self.state.acc[a:] = self.gravity
        self.neighbours.invalidate()
        return ids

    def park(self, index: np.ndarray, ids: np.ndarray) -> None:
        """Take the particles at ``index`` (with ``ids``) out of play: out of reach, at rest,
        until the next rebuild compacts them away."""
        s = self.state
        s.alive[index] = False
        s.pos[index] = 3.0 * self.d0 * ids + 1j * _PARK_Y
        s.vel[index] = 0.0
        if self.spin:
            s.omega[index] = 0.0
        self.neighbours.parked(s, index)

    # -- where particles can be -------------------------------------------------------------
    def particles_near(self, lo: complex, hi: complex) -> np.ndarray:
        """Indices of the particles that can lie in the rectangle from ``lo`` to ``hi``
        (corners) at the end of any step until ``lists_key`` changes: those whose place at
        the last rebuild lies within a skin of it (twice what the rebuild check allows), and
        those inserted since; every particle where the integrator moves them after that
        check."""
        if self.integrator.moves_after_forces:
            return np.arange(self.state.n)
        return self.neighbours.near(self.state, lo, hi, self.neighbours.skin)

    @property
    def lists_key(self) -> tuple[int, int]:
        """Changes whenever ``particles_near`` may answer differently: at a rebuild (which
        may also compact and reorder the particles) and at an insertion."""
        return self.neighbours.rebuilds, self.state.n

    # -- the step --------------------------------------------------------------------------------
    def prime(self) -> None:
        """The lists and forces of a run's first step (a restored engine has its own)."""
        self.neighbours.rebuild(self.state, self.contact_groups)
        self._compute_forces()

    def advance(self, k: int) -> None:
        """Do ``k`` steps."""
        if self.spin:
            self._advance_spinning(k)
            return
        state, dt, integrator, neighbours = self.state, self.dt, self.integrator, self.neighbours
        for _ in range(k):
            integrator.before_forces(state, dt)
            if neighbours.needs_rebuild(state):
                neighbours.rebuild(state, self.contact_groups)
            self._compute_forces()
            integrator.after_forces(state, dt)

    def _advance_spinning(self, k: int) -> None:
        """``advance`` with rotation: the spins are advanced beside the velocities."""
        state, dt, integrator, neighbours = self.state, self.dt, self.integrator, self.neighbours
        for _ in range(k):
            integrator.before_forces(state, dt)
            integrator.spin_before_forces(state, dt)
            if neighbours.needs_rebuild(state):
                neighbours.rebuild(state, self.contact_groups)
            self._compute_forces()
            integrator.after_forces(state, dt)
            integrator.spin_after_forces(state, dt)

    def _compute_forces(self) -> None:
        state = self.state
        total = torque = None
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
            if peak > self.window_overlap:
                self.window_overlap = peak
            total = f if total is None else total + f
            if self.spin:
                sums = torque_sums(group)
                torque = sums if torque is None else torque + sums
        if self.spin:
            angular_accelerations(state, torque)
        if total is None:
            state.acc[:] = self.gravity
        else:
            np.multiply(total, state.inv_mass, out=state.acc)
            state.acc += self.gravity

    def take_window_overlap(self) -> float:
        """The largest overlap since the last call, which starts a new window."""
        window, self.window_overlap = self.window_overlap, 0.0
        return window

    def current_overlap(self) -> float:
        """The largest overlap among the contacts as of the last force evaluation."""
        return max(
            (float(g.xi.max()) for g in self.contact_groups if len(g.xi)),
            default=0.0,
        )

    # -- checkpoints -------------------------------------------------------------------------
    def checkpoint_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(JSON-able fields, arrays): the line walls present and the overlap window; the
        neighbour list, the contact groups and the integrator hand their own parts."""
        meta = {"window_overlap": self.window_overlap, "line_tags": list(self._line_segments)}
        arrays = {}
        for tag, (a, b, f) in self._line_segments.items():
            arrays[f"lines.{tag}.a"], arrays[f"lines.{tag}.b"], arrays[f"lines.{tag}.f"] = a, b, f
        return meta, arrays

    def restore_state(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``checkpoint_state`` (before the contact lists, which index the line
        walls)."""
        self._line_segments = {
            tag: (arrays[f"lines.{tag}.a"], arrays[f"lines.{tag}.b"], arrays[f"lines.{tag}.f"])
            for tag in meta["line_tags"]
        }
        self._sync_lines()
        self.window_overlap = float(meta["window_overlap"])
