"""Contact candidates (Verlet lists) and the per-step contact geometry force laws read.

Two groups exist: ``PairContacts`` (free particle against free particle or fixed wall disc)
and ``LineContacts`` (free particle against an exact wall segment). Each keeps a Verlet list
of candidates within the contact distance plus a skin, rebuilt by the simulation when some
particle has moved more than half the skin, and per-contact history columns that force laws
declare. History is carried across rebuilds by sorted int64 pair keys and ``searchsorted``.

Every step the group fills the fields of ``ContactBatch`` for the whole list at once, with
a 0/1 ``touch`` mask instead of compressing to touching pairs; force laws then add scalar
normal (``fn``, repulsive > 0) and tangential (``ft``, along ``t = i n``) forces into them,
in place: the two accumulators are the group's own arrays, which a law cannot replace.

A group works in one floating-point precision, ``dtype`` (``[numerics] dtype``): float64 by
default, or float32 for the per-contact geometry, forces and history. Positions stay double:
each pair's separation is taken in double and only then rounded, so single precision costs
a relative 6e-8 on the separation, not on the positions (an overlap of 1e-3 d0 at 300 d0
from the origin would otherwise be lost).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .accumulators import Accumulator, AccumulatorReplaced
from .cellgrid import StaticDiscGrid
from .errors import PluginError
from .rotation import add_slip
from .scatter import Incidence
from .state import ParticleState

if TYPE_CHECKING:
    from .interfaces import ForceLaw

PRECISIONS = ("float64", "float32")  # what ``[numerics] dtype`` may name
_WALL_KEY = np.int64(1) << 31


def _xy(z: np.ndarray) -> np.ndarray:
    return np.column_stack((z.real, z.imag))


def _take(values: np.ndarray, index: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``values[index]`` into ``out``. The indices are valid, so ``mode="clip"`` changes
    nothing but the speed: with the default "raise" numpy buffers ``out`` (3.5x slower at
    3e5 elements). The method, not ``np.take``: 0.6 us less a call at fig1's sizes."""
    return values.take(index, out=out, mode="clip")


class ContactBatch(ABC):
    """What a force law sees: one entry per candidate contact, aligned with ``history``.

    Fields (arrays of the list's length unless said otherwise):
      ``i``, ``j``: indices into ``state.pos_all`` (``j`` is -1 for line walls);
      ``n``: unit normal from i towards its partner (complex); ``t`` = 1j * n is the tangent;
      ``xi``: overlap, clipped at zero; ``touch``: True where the pair overlaps;
      ``vn``, ``vt``: normal and tangential parts of v_i - v_j (vn > 0 when approaching);
      ``m_eff``: reduced mass (m_i for walls); ``m_touch``: m_eff where touching, else 0;
      ``d_i``, ``d_j``: diameters (a line wall's partner has the scene's d0);
      ``touch_t``: ``touch`` restricted to contacts with friction;
      ``fn``, ``ft``: the force accumulators laws write into in place (read-only
      attributes: ``contacts.fn += f`` works, ``contacts.fn = f`` raises); ``dt``: the time step;
      ``history``: the per-contact columns the scene's force laws declared;
      ``real``, ``complex``: the group's precision (float64 and complex128 by default), the
      dtype of every per-contact field and of ``scratch``'s arrays.

    With ``spin`` (a scene with rotation, ``granflow.rotation``) ``vt`` includes the
    partners' spin at the contact point, ``omega_i`` and ``omega_j`` are the partners'
    angular velocities (a wall's is 0) and ``spin_incidence`` sums the torques; with
    ``rolling`` as well (a law that declares ``rolling``), ``tr`` is a third accumulator, of
    torques on i (-tr on its partner), summed through ``rolling_incidence``. ``flat`` says
    that the partners are flat lines (``d_j`` is then a nominal d0, no radius of curvature).

    The fields are refilled in place every step (work arrays of the list's length, made at
    each rebuild), so a law or observer that keeps one beyond the step must copy it; a law
    that needs room for its own intermediate results asks ``scratch``.

    A subclass is one kind of contact group: it keeps its candidate list (``rebuild``, and
    ``list_arrays`` and ``restore_list`` for checkpoints) and fills the fields (``update``).
    """

    # filled by ``update`` (the other fields are set from the start; the spins with spin)
    n: np.ndarray
    vn: np.ndarray
    vt: np.ndarray
    omega_i: np.ndarray
    omega_j: np.ndarray
    r_i: np.ndarray  # with spin, set at each rebuild: d_i / 2, d_j / 2
    r_j: np.ndarray

    def __init__(
        self,
        history_columns: tuple[str, ...],
        dt: float,
        dtype: str = "float64",
        spin: bool = False,
        rolling: bool = False,
    ) -> None:
        self.history_columns = history_columns
        self.dt = dt
        self.spin = spin
        self.rolling = rolling
        self.real = np.dtype(dtype).type
        self.complex = np.result_type(self.real, np.complex64).type
        self.history: dict[str, np.ndarray] = {}
        self.keys = np.empty(0, np.int64)
        self.friction: np.ndarray | None = None
        self._set_empty()

    def _set_empty(self) -> None:
        empty = np.empty(0, self.real)
        self.i = np.empty(0, np.intp)
        self.j = np.empty(0, np.intp)
        self.m_eff = empty
        self.d_i = empty
        self.d_j = empty
        self.xi = empty  # geometry of the last update: none yet
        self.touch = np.empty(0, bool)
        self.incidence = Incidence(np.empty(0, np.intp), None, 0, self.complex)
        self.spin_incidence: Incidence | None = None
        self.rolling_incidence: Incidence | None = None
        for name in self.history_columns:
            self.history[name] = empty
        self.size = 0
        self._fresh_work()

    def __len__(self) -> int:
        return self.size

    @abstractmethod
    def rebuild(self, state: ParticleState, skin: float, by_index: bool = False) -> None:
        """New candidate list from the current positions, ordered by pair key, or with
        ``by_index`` by particle index (memory order)."""

    @abstractmethod
    def update(self, state: ParticleState) -> None:
        """Fill the geometry fields from the current positions and velocities."""

    @abstractmethod
    def list_arrays(self) -> dict[str, np.ndarray]:
        """The candidate list and its history, for checkpoints."""

    @abstractmethod
    def restore_list(self, state: ParticleState, arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``list_arrays``."""

    def _adopt(
        self, keys: np.ndarray | None, rows_i: np.ndarray, rows_j: np.ndarray | None, n_free: int
    ) -> None:
        """Carry history to the new list by pair key and build the incidence matrix.

        ``keys`` (sorted) are only needed, and only computed, when some law keeps history.
        ``rows_i``/``rows_j`` are free-particle rows of each pair's members; a negative
        ``rows_j`` (a wall) or ``rows_j=None`` gets no reaction force.
        """
        self.size = len(rows_i)
        self._fresh_work()
        if self.history_columns:
            assert keys is not None
            self._carry_history(keys)
        self.incidence = Incidence(rows_i, rows_j, n_free, self.complex)
        if self.spin:  # the radii at which the slip takes the spins
            self.r_i, self.r_j = 0.5 * self.d_i, 0.5 * self.d_j
            self.spin_incidence = Incidence(rows_i, rows_j, n_free, self.complex, reaction=1.0)
        if self.rolling:
            self.rolling_incidence = Incidence(rows_i, rows_j, n_free, self.real)

    def _carry_history(self, keys: np.ndarray) -> None:
        """History columns for the new list: old values where a pair key survives, else 0.
        The old keys are looked up sorted (a list in memory order sorts them first)."""
        found = source = None
        old = self.keys
        if len(old) and len(keys):
            by_key = None if bool(np.all(old[1:] >= old[:-1])) else np.argsort(old)
            ref = old if by_key is None else old[by_key]
            where = np.minimum(np.searchsorted(ref, keys), len(ref) - 1)
            found = ref[where] == keys
            source = where[found] if by_key is None else by_key[where[found]]
        for name in self.history_columns:
            new = np.zeros(len(keys), self.real)
            if found is not None:
                new[found] = self.history[name][source]
            self.history[name] = new
        self.keys = keys

    def _history_arrays(self) -> dict[str, np.ndarray]:
        return {"keys": self.keys, **{f"history.{k}": v for k, v in self.history.items()}}

    def _restore_history(self, arrays: dict[str, np.ndarray]) -> None:
        self.keys = arrays["keys"].astype(np.int64)
        for name in self.history_columns:
            self.history[name] = arrays[f"history.{name}"].astype(self.real)

    fn = Accumulator()  # the normal forces (repulsive > 0), added into in place
    ft = Accumulator()  # the tangential forces (along t), added into in place
    tr = Accumulator()  # the rolling torques on i, with a rolling law only
    flat: ClassVar[bool] = False  # partners are flat lines

    def _hold(self, fn: np.ndarray, ft: np.ndarray, tr: np.ndarray | None = None) -> None:
        """Take ``fn``, ``ft`` (and ``tr``, with ``rolling``) as this batch's accumulators."""
        self.__dict__["fn"], self.__dict__["ft"] = fn, ft
        if tr is not None:
            self.__dict__["tr"] = tr

    def _fresh_work(self) -> None:
        """New work arrays for a list of a new length, the accumulators among them."""
        self._work: dict[tuple[str, type], np.ndarray] = {}
        tr = self.scratch("core.tr") if self.rolling else None
        self._hold(self.scratch("core.fn"), self.scratch("core.ft"), tr)

    def scratch(self, name: str, dtype: type | None = None) -> np.ndarray:
        """A work array of the list's length (of the group's ``real`` dtype unless said), the
        same one for ``name`` at every step until the next rebuild; its contents are whatever
        its last user left. Lets a force law keep its intermediate results out of new arrays
        (at 10^5 contacts every new array is a trip to memory); names are the caller's,
        prefixed with its own to stay apart."""
        key = (name, self.real if dtype is None else dtype)
        buf = self._work.get(key)
        if buf is None:
            buf = self._work[key] = np.empty(self.size, key[1])
        return buf

    def _narrowed(self, wide: np.ndarray, name: str) -> np.ndarray:
        """Where a double result is to be rounded to the group's precision: ``wide`` itself
        in double (the operation then runs in place), else the work array ``name``."""
        return wide if wide.dtype == self.complex else self.scratch(name, self.complex)

    def pair_forces(self) -> np.ndarray:
        """The force on each pair's first particle, (i ft - fn) n (complex), into the work
        array ``core.f`` (for a chunk of the list: ``granflow.threads``)."""
        c = self.complex
        f = np.multiply(1j, self.ft, out=self.scratch("core.c1", c))
        np.subtract(f, self.fn, out=f)  # the product into another array, as in ``update``
        out = self.scratch("core.f", c)
        np.multiply(f, self.n, out=out)
        return out

    def forces_on_particles(self) -> np.ndarray:
        """Sum of this group's pair forces on each free particle (complex). An expression
        of temporaries, not ``pair_forces``: on big arrays numpy reuses them in place, which
        touches one array less than a product into a third (15 % faster at 3e5 pairs)."""
        return self.incidence.sum((1j * self.ft - self.fn) * self.n)

    def _clear_derived(self) -> None:
        """Reset the accumulators and forget the fields derived on demand."""
        self.fn.fill(0.0)
        self.ft.fill(0.0)
        if self.rolling:
            self.tr.fill(0.0)
        self._m_touch: np.ndarray | None = None
        self._touch_t: np.ndarray | None = None

    @property
    def m_touch(self) -> np.ndarray:
        """m_eff where touching, else 0 (computed once per step, when a law first asks)."""
        if self._m_touch is None:
            self._m_touch = np.multiply(self.m_eff, self.touch, out=self.scratch("core.m_touch"))
        return self._m_touch

    @property
    def touch_t(self) -> np.ndarray:
        """``touch`` restricted to contacts with friction (computed on demand)."""
        if self._touch_t is None:
            self._touch_t = (
                self.touch
                if self.friction is None
                else np.multiply(self.touch, self.friction, out=self.scratch("core.touch_t"))
            )
        return self._touch_t

    def apply_laws(self, laws: Sequence[ForceLaw]) -> None:
        """Every law adds its forces into ``fn`` and ``ft``, in order; then the per-contact
        friction switches apply to the tangential force. A law that replaces an
        accumulator instead of writing into it is refused, naming it."""
        try:
            for law in laws:
                law.add_forces(self)
        except AccumulatorReplaced as exc:
            cls = type(law)
            raise PluginError(f"force law {cls.__module__}.{cls.__qualname__}: {exc}") from None
        if self.friction is not None:
            np.multiply(self.ft, self.friction, out=self.ft)


class PairContacts(ContactBatch):
    """Free particle against free particle or fixed wall disc."""

    # what ``update`` reads besides the work arrays: a slice of each makes a chunk of the list
    chunk_fields: ClassVar[tuple[str, ...]] = ("i", "j", "sum_r", "m_eff", "d_i", "d_j")

    def __init__(
        self,
        state: ParticleState,
        wall_friction: np.ndarray,
        history: tuple[str, ...],
        dt: float,
        dtype: str = "float64",
        spin: bool = False,
        rolling: bool = False,
    ) -> None:
        super().__init__(history, dt, dtype, spin, rolling)
        w = state.n_walls
        self._wall_pos = state.pos_all[:w].copy()
        self._wall_dmax = float(state.diam_all[:w].max()) if w else 0.0
        self._wall_grid: StaticDiscGrid | None = None
        self._wall_friction = np.asarray(wall_friction, float)
        self._all_frictional = bool(np.all(self._wall_friction > 0))

    def rebuild(self, state: ParticleState, skin: float, by_index: bool = False) -> None:
        """New candidate list from the current positions (dead particles compacted away),
        ordered by pair key, or with ``by_index`` by particle index (memory order)."""
        w, n = state.n_walls, state.n
        if n == 0:
            self.set_list(state, np.empty(0, np.intp), np.empty(0, np.intp), "given")
            return
        tree = cKDTree(_xy(state.pos), balanced_tree=False, compact_nodes=False)
        dmax = float(state.diam.max())
        ff = tree.query_pairs(dmax + skin, output_type="ndarray").astype(np.intp)
        i_parts, j_parts = [ff[:, 0] + w], [ff[:, 1] + w]
        if w:
            wall_reach = 0.5 * (dmax + self._wall_dmax) + skin
            grid = self._wall_grid
            if grid is None or grid.reach < wall_reach:  # built once; again only if sizes grow
                grid = self._wall_grid = StaticDiscGrid(self._wall_pos, 1.1 * wall_reach)
            fi, fw = grid.candidates(state.pos)
            i_parts.append(fi + w)
            j_parts.append(fw)
        i = np.concatenate(i_parts)
        j = np.concatenate(j_parts)
        d_all = state.diam_all
        reach = 0.5 * (d_all[i] + d_all[j]) + skin
        near = np.abs(state.pos_all[j] - state.pos_all[i]) < reach
        self.set_list(state, i[near], j[near], "index" if by_index else "key")

    def set_list(self, state: ParticleState, i: np.ndarray, j: np.ndarray, order: str) -> None:
        """Adopt the candidate pairs (i, j) sorted by ``order``: "key" (by pair key where a
        law keeps history: fast lookups, i grouped), "index" (by i, then j: gathers in
        memory order) or "given": per-pair constants, keys, history, incidence."""
        w = state.n_walls
        is_free = j >= w
        keys = None
        if self.history_columns:
            ids_i = state.ids[i - w]
            ids_j = np.where(is_free, state.ids[np.maximum(j - w, 0)], 0)
            lo, hi = np.minimum(ids_i, ids_j), np.maximum(ids_i, ids_j)
            keys = np.where(is_free, (lo << 32) | hi, (ids_i << 32) | (_WALL_KEY + j))
        sort = None
        if order == "index":  # the pairs are distinct: one key i * size + j sorts as (i, j)
            sort = np.argsort(i * len(state.diam_all) + j)  # lexsort's order, in half its time
        elif order == "key" and keys is not None:
            sort = np.argsort(keys)
        if sort is not None:
            i, j, is_free = i[sort], j[sort], is_free[sort]
            keys = None if keys is None else keys[sort]
        d_all, real = state.diam_all, self.real
        self.i, self.j = i, j
        d_i, d_j = d_all[i], d_all[j]
        self.sum_r = (0.5 * (d_i + d_j)).astype(real, copy=False)
        self.d_i, self.d_j = d_i.astype(real, copy=False), d_j.astype(real, copy=False)
        m_i = state.mass[i - w]
        m_j = np.where(is_free, state.mass[np.maximum(j - w, 0)], 1.0)
        m_eff = np.where(is_free, m_i * m_j / (m_i + m_j), m_i)  # walls: infinite mass
        self.m_eff = m_eff.astype(real, copy=False)
        if self._all_frictional:
            self.friction = None
        else:
            friction = np.where(is_free, 1.0, self._wall_friction[np.minimum(j, w - 1)])
            self.friction = friction.astype(real, copy=False)
        self._adopt(keys, i - w, j - w, state.n)

    def list_arrays(self) -> dict[str, np.ndarray]:
        """The candidate list and its history, for checkpoints."""
        return {"i": self.i, "j": self.j, **self._history_arrays()}

    def restore_list(self, state: ParticleState, arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``list_arrays``."""
        self.set_list(state, arrays["i"].astype(np.intp), arrays["j"].astype(np.intp), "given")
        self._restore_history(arrays)

    def update(self, state: ParticleState) -> None:
        """Fill the geometry fields from the current positions and velocities (into the
        group's work arrays: the same arithmetic, no new arrays). The gathers and the
        differences are taken in double, then rounded to the group's precision."""
        pa, va = state.pos_all, state.vel_all
        c, wide = self.complex, np.complex128
        pj = _take(pa, self.j, self.scratch("core.dr", wide))
        pi = _take(pa, self.i, self.scratch("core.c1", wide))
        dr = np.subtract(pj, pi, out=self._narrowed(pj, "core.dr_narrow"))
        dist = np.abs(dr, out=self.scratch("core.dist"))  # never 0: refused at build
        xi = np.subtract(self.sum_r, dist, out=self.scratch("core.xi"))
        self.touch = np.greater(xi, 0.0, out=self.scratch("core.touch", np.bool_))
        self.xi = np.maximum(xi, 0.0, out=xi)
        # n = dr / dist as numpy's complex division by a real computes it (1/dist, then a
        # product): the same bits, at a third of the time of the division's general loop
        inv = np.divide(1.0, dist, out=self.scratch("core.inv_dist"))
        self.n = np.multiply(dr, inv, out=self.scratch("core.n", c))
        vi = _take(va, self.i, self.scratch("core.c1", wide))
        vj = _take(va, self.j, self.scratch("core.c2", wide))
        dv = np.subtract(vi, vj, out=self._narrowed(vi, "core.dv_narrow"))
        conj = np.conjugate(self.n, out=self.scratch("core.c2", c))
        # never a complex product in place: numpy 2.4 rounds it otherwise for one element
        rel = np.multiply(dv, conj, out=self.scratch("core.rel", c))
        self.vn = rel.real
        self.vt = rel.imag
        if self.spin:
            add_slip(self, state.omega_all, two_sided=True)
        self._clear_derived()

    def adopt_chunks(self) -> None:
        """Take as this group's fields the work arrays that ``update`` filled chunk by chunk
        (``granflow.threads``; the force laws wrote into the group's own accumulators)."""
        c = self.complex
        self.xi, self.n = self.scratch("core.xi"), self.scratch("core.n", c)
        self.touch = self.scratch("core.touch", np.bool_)
        rel = self.scratch("core.rel", c)
        self.vn, self.vt = rel.real, rel.imag
        if self.spin:
            self.omega_i = self.scratch("spin.omega_i", np.float64)
            self.omega_j = self.scratch("spin.omega_j", np.float64)
        self._m_touch = self._touch_t = None


class LineContacts(ContactBatch):
    """Free particle against an exact wall segment: the partner is a virtual disc of
    diameter d0 and infinite mass at the contact point."""

    flat = True

    def __init__(
        self,
        a: np.ndarray,
        b: np.ndarray,
        friction: np.ndarray,
        d0: float,
        history: tuple[str, ...],
        dt: float,
        dtype: str = "float64",
        spin: bool = False,
        rolling: bool = False,
    ) -> None:
        super().__init__(history, dt, dtype, spin, rolling)
        self.set_segments(a, b, friction)
        self.d0 = d0

    def set_segments(self, a: np.ndarray, b: np.ndarray, friction: np.ndarray) -> None:
        """Replace the segments (the caller rebuilds the list afterwards)."""
        self.a: NDArray[np.complex128] = np.asarray(a, np.complex128)
        self.ab: NDArray[np.complex128] = np.asarray(b, np.complex128) - self.a
        self.ab2: NDArray[np.float64] = np.maximum(np.abs(self.ab) ** 2, 1e-300)
        self.seg_friction = np.asarray(friction, float)
        self.keys = np.empty(0, np.int64)

    def _closest(self, p: NDArray[np.complex128], s: NDArray[np.intp]) -> NDArray[np.complex128]:
        a, ab = self.a[s], self.ab[s]
        u = np.clip(((p - a) * ab.conj()).real / self.ab2[s], 0.0, 1.0)
        return a + u * ab

    def rebuild(self, state: ParticleState, skin: float, by_index: bool = False) -> None:
        """New candidate list: every (particle, segment) closer than radius + skin, ordered
        by pair key, or with ``by_index`` by particle index."""
        if state.n == 0 or len(self.a) == 0:
            self.set_list(state, np.empty(0, np.intp), np.empty(0, np.intp), "given")
            return
        p = state.pos[:, None]
        s = np.arange(len(self.a))[None, :]
        dist = np.abs(self._closest(p, s) - p)
        fi, fs = np.nonzero(dist < 0.5 * state.diam[:, None] + skin)  # by particle index
        self.set_list(state, fi + state.n_walls, fs, "given" if by_index else "key")

    def set_list(self, state: ParticleState, i: np.ndarray, seg: np.ndarray, order: str) -> None:
        """Adopt the candidates (particle i, segment seg), sorted by pair key where a law
        keeps history and ``order`` is "key", else in the order given."""
        keys = None
        if self.history_columns:
            keys = (state.ids[i - state.n_walls] << 32) | seg
            if order == "key":
                sort = np.argsort(keys)
                keys, i, seg = keys[sort], i[sort], seg[sort]
        fi = i - state.n_walls
        self.i, self.seg = i, seg
        self.j = np.full(len(i), -1, np.intp)
        real = self.real
        self.d_i = state.diam[fi].astype(real, copy=False)
        self.d_j = np.full(len(i), self.d0, real)
        self.radius = 0.5 * state.diam[fi]
        self.m_eff = state.mass[fi].astype(real, copy=False)
        friction = None if np.all(self.seg_friction > 0) else self.seg_friction[seg]
        self.friction = None if friction is None else friction.astype(real, copy=False)
        self._adopt(keys, fi, None, state.n)

    def list_arrays(self) -> dict[str, np.ndarray]:
        """The candidate list and its history, for checkpoints."""
        return {"i": self.i, "seg": self.seg, **self._history_arrays()}

    def restore_list(self, state: ParticleState, arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``list_arrays``."""
        self.set_list(state, arrays["i"].astype(np.intp), arrays["seg"].astype(np.intp), "given")
        self._restore_history(arrays)

    def update(self, state: ParticleState) -> None:
        """The geometry fields, worked in double (the group is small: particles beside a
        line wall) and rounded to the group's precision."""
        p = state.pos_all[self.i]
        dr = self._closest(p, self.seg) - p
        dist = np.abs(dr)
        xi = self.radius - dist
        self.touch = xi > 0.0
        self.xi = np.maximum(xi, 0.0).astype(self.real, copy=False)
        np.maximum(dist, 1e-300, out=dist)
        n = dr / dist
        rel = (state.vel_all[self.i] * n.conj()).astype(self.complex, copy=False)
        self.n = n.astype(self.complex, copy=False)
        self.vn = rel.real
        self.vt = rel.imag
        if self.spin:
            add_slip(self, state.omega_all, two_sided=False)
        self._clear_derived()
