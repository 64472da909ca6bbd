"""Particle state as a struct of arrays with spare capacity for insertions.

Positions and velocities are complex numbers (x + iy). Fixed wall discs sit in the first
``n_walls`` slots of the combined ``pos_all``/``vel_all``/``diam_all`` buffers so that one
gather serves particle-particle and particle-wall contacts alike; the free particles follow,
and ``pos``, ``vel``, ... are views of their live part. Views are refreshed whenever the
number of particles changes, so code must not hold on to them across insertions or
compaction.

A state whose scene turns rotation on (``spin``) also has an angular velocity per slot,
``omega_all`` (walls included, which never spin) with its view ``omega``, and the columns
``alpha`` (angular acceleration) and ``inv_inertia``; a state without has none of them.
"""

from __future__ import annotations

import hashlib

import numpy as np
from numpy.typing import NDArray

_FREE_COLUMNS = {"acc": np.complex128, "mass": np.float64, "inv_mass": np.float64}
_SPIN_COLUMNS = ("alpha", "inv_inertia")  # angular acceleration, 1 / I
SPIN_ARRAYS = ("omega_all", "omega", *_SPIN_COLUMNS)  # what only a spinning state has


class ParticleState:
    """Free particles (with extra columns plugins may add) and the fixed wall discs."""

    # views of the live part of the buffers, refreshed whenever the count changes: walls and
    # free particles (``*_all``), free particles only, and the columns of ``_FREE_COLUMNS``
    pos_all: NDArray[np.complex128]
    vel_all: NDArray[np.complex128]
    diam_all: NDArray[np.float64]
    pos: NDArray[np.complex128]
    vel: NDArray[np.complex128]
    diam: NDArray[np.float64]
    ids: NDArray[np.int64]
    alive: NDArray[np.bool_]
    acc: NDArray[np.complex128]
    mass: NDArray[np.float64]
    inv_mass: NDArray[np.float64]
    # with rotation only (``spin``): angular velocities (walls and free, free), the columns
    # of ``_SPIN_COLUMNS``
    omega_all: NDArray[np.float64]
    omega: NDArray[np.float64]
    alpha: NDArray[np.float64]
    inv_inertia: NDArray[np.float64]

    def __init__(self, wall_pos: np.ndarray, wall_diam: np.ndarray, capacity: int) -> None:
        self.n_walls = int(len(wall_pos))
        self.capacity = max(int(capacity), 1)
        self.n = 0
        self.next_id = 0
        total = self.n_walls + self.capacity
        self._pos_all = np.zeros(total, np.complex128)
        self._vel_all = np.zeros(total, np.complex128)
        self._diam_all = np.zeros(total, np.float64)
        self._pos_all[: self.n_walls] = wall_pos
        self._diam_all[: self.n_walls] = wall_diam
        self._all_buffers = ["_pos_all", "_vel_all", "_diam_all"]  # "_omega_all" with spin
        self.inertia_factor: float | None = None  # I = factor m r^2 once ``spin`` is called
        self._ids = np.zeros(self.capacity, np.int64)
        self._alive = np.ones(self.capacity, bool)
        self._columns: dict[str, np.ndarray] = {
            name: np.zeros(self.capacity, dtype) for name, dtype in _FREE_COLUMNS.items()
        }
        self._scratch: dict[tuple[str, type], np.ndarray] = {}
        self._refresh_views()

    # -- layout -----------------------------------------------------------------------
    def scratch(self, name: str, dtype: type = np.complex128) -> np.ndarray:
        """A work array of one entry per free particle, the same memory for ``name`` at
        every call while the count allows: its contents are whatever its last user left.
        For the per-step arithmetic of integrators and the rebuild check, so that the step
        makes no new arrays; names are the caller's, prefixed with its own to stay apart."""
        key = (name, dtype)
        buf = self._scratch.get(key)
        if buf is None or len(buf) < self.n:
            buf = self._scratch[key] = np.empty(self.capacity, dtype)
        return buf[: self.n]

    def add_column(self, name: str, dtype: type = np.float64) -> np.ndarray:
        """Add a per-particle column (zero-filled) that follows insertions and compaction."""
        if name not in self._columns:
            self._columns[name] = np.zeros(self.capacity, dtype)
            self._refresh_views()
        return self.column(name)

    def column(self, name: str) -> np.ndarray:
        """The live part of a column added with ``add_column``."""
        return self._columns[name][: self.n]

    def spin(self, inertia_factor: float) -> None:
        """Give every particle an angular velocity (zero where it has none yet) and a
        moment of inertia I = ``inertia_factor`` m r^2, kept for the particles inserted
        later; the walls never spin. For a scene with rotation (``granflow.rotation``)."""
        if "_omega_all" not in self._all_buffers:
            self._omega_all = np.zeros(self.n_walls + self.capacity, np.float64)
            self._all_buffers.append("_omega_all")
        for name in _SPIN_COLUMNS:
            self._columns.setdefault(name, np.zeros(self.capacity, np.float64))
        self.inertia_factor = float(inertia_factor)
        self._refresh_views()
        self._set_inertia(0, self.n)

    @property
    def spinning(self) -> bool:
        """Whether the particles have angular velocities (``spin``)."""
        return self.inertia_factor is not None

    def _set_inertia(self, a: int, b: int) -> None:
        if self.inertia_factor is not None:
            r = 0.5 * self._diam_all[self.n_walls + a : self.n_walls + b]
            inertia = self.inertia_factor * self._columns["mass"][a:b] * r * r
            self._columns["inv_inertia"][a:b] = 1.0 / inertia

    def _refresh_views(self) -> None:
        w, n = self.n_walls, self.n
        for attr in self._all_buffers:
            buf = getattr(self, attr)
            setattr(self, attr[1:], buf[: w + n])  # pos_all, ...
            setattr(self, attr[1:-4], buf[w : w + n])  # pos, ...
        self.ids = self._ids[:n]
        self.alive = self._alive[:n]
        for name, buf in self._columns.items():
            setattr(self, name, buf[:n])

    def _grow(self, needed: int) -> None:
        new_capacity = max(needed, 2 * self.capacity)
        w = self.n_walls
        for attr in self._all_buffers:
            old = getattr(self, attr)
            new = np.zeros(w + new_capacity, old.dtype)
            new[: w + self.n] = old[: w + self.n]
            setattr(self, attr, new)
        for attr in ("_ids", "_alive"):
            old = getattr(self, attr)
            new = (
                np.ones(new_capacity, old.dtype)
                if attr == "_alive"
                else np.zeros_like(old, shape=new_capacity)
            )
            new[: self.n] = old[: self.n]
            setattr(self, attr, new)
        for name, old in self._columns.items():
            new = np.zeros(new_capacity, old.dtype)
            new[: self.n] = old[: self.n]
            self._columns[name] = new
        self.capacity = new_capacity

    # -- changes ------------------------------------------------------------------------
    def insert(
        self, pos: np.ndarray, diam: np.ndarray, mass: np.ndarray, vel: np.ndarray | None = None
    ) -> np.ndarray:
        """Append particles; returns their new ids. Extra columns start at zero."""
        k = len(pos)
        if self.n + k > self.capacity:
            self._grow(self.n + k)
        a, b = self.n, self.n + k
        w = self.n_walls
        self._pos_all[w + a : w + b] = pos
        self._vel_all[w + a : w + b] = 0.0 if vel is None else vel
        self._diam_all[w + a : w + b] = diam
        if self.spinning:
            self._omega_all[w + a : w + b] = 0.0
        new_ids = np.arange(self.next_id, self.next_id + k, dtype=np.int64)
        self._ids[a:b] = new_ids
        self._alive[a:b] = True
        for buf in self._columns.values():
            buf[a:b] = 0
        self._columns["mass"][a:b] = mass
        self._columns["inv_mass"][a:b] = 1.0 / np.asarray(mass, float)
        self._set_inertia(a, b)
        self.next_id += k
        self.n = b
        self._refresh_views()
        return new_ids

    def compact(self) -> None:
        """Drop the particles marked dead, keeping the order of the rest."""
        if self.alive.all():
            return
        keep = np.flatnonzero(self.alive)
        k = len(keep)
        w = self.n_walls
        for attr in self._all_buffers:
            buf = getattr(self, attr)
            buf[w : w + k] = buf[w + keep]
        self._ids[:k] = self._ids[keep]
        for buf in self._columns.values():
            buf[:k] = buf[keep]
        self._alive[:k] = True
        self.n = k
        self._refresh_views()

    def reorder(self, order: np.ndarray) -> None:
        """Put the free particles in the order ``order`` (a permutation of their slots),
        every column with them: ids stay with their particles, only the memory order moves."""
        w, n = self.n_walls, self.n
        for attr in self._all_buffers:
            buf = getattr(self, attr)
            buf[w : w + n] = buf[w + order]
        self._ids[:n] = self._ids[order]
        self._alive[:n] = self._alive[order]
        for buf in self._columns.values():
            buf[:n] = buf[order]

    # -- checkpoints ------------------------------------------------------------------------
    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every live slot of every buffer, walls included (and the spin, where there is
        one), for a checkpoint."""
        w, n = self.n_walls, self.n
        arrays = {attr[1:]: getattr(self, attr)[: w + n].copy() for attr in self._all_buffers}
        arrays |= {
            "ids": self.ids.copy(),
            "alive": self.alive.copy(),
            "counters": np.array([n, self.next_id, w], np.int64),
        }
        for name, buf in self._columns.items():
            arrays[f"column.{name}"] = buf[:n].copy()
        if self.inertia_factor is not None:
            arrays["inertia_factor"] = np.array([self.inertia_factor])
        return arrays

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> ParticleState:
        """The state ``to_arrays`` saved (walls, particles, every column, the spin), with
        room for a quarter more particles: nothing is placed or drawn to make it."""
        n, next_id, w = (int(v) for v in arrays["counters"])
        state = cls(arrays["pos_all"][:w], arrays["diam_all"][:w], int(1.25 * n) + 64)
        if "inertia_factor" in arrays:
            state.spin(float(arrays["inertia_factor"][0]))
        state.n, state.next_id = n, next_id
        for attr in state._all_buffers:
            getattr(state, attr)[: w + n] = arrays[attr[1:]]
        state._ids[:n] = arrays["ids"]
        state._alive[:n] = arrays["alive"]
        for key, saved in arrays.items():
            if key.startswith("column."):
                name = key[len("column.") :]
                column = state._columns.setdefault(name, np.zeros(state.capacity, saved.dtype))
                column[:n] = saved
        state._refresh_views()
        return state

    # -- reading --------------------------------------------------------------------------
    @property
    def n_alive(self) -> int:
        """Particles still in play (parked ones excluded)."""
        return int(np.count_nonzero(self.alive))

    def live(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Copies of (ids, positions, velocities, diameters) of the particles in play."""
        m = self.alive
        return self.ids[m].copy(), self.pos[m].copy(), self.vel[m].copy(), self.diam[m].copy()

    def sha256(self) -> str:
        """Hash of the ids, positions and velocities of the particles in play, by id, and
        of their angular velocities where they spin."""
        ids, pos, vel, _ = self.live()
        order = np.argsort(ids, kind="stable")
        parts = [ids[order], pos[order], vel[order]]
        if self.spinning:
            parts.append(self.omega[self.alive][order])
        digest = hashlib.sha256()
        for arr in parts:
            digest.update(np.ascontiguousarray(arr).tobytes())
        return digest.hexdigest()
