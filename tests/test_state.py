"""Particle state: insertion beyond capacity, compaction, extra columns, hashing."""

from __future__ import annotations

import typing

import numpy as np

from granflow.state import _FREE_COLUMNS, SPIN_ARRAYS, ParticleState


def test_insert_grow_compact_keep_every_column_aligned() -> None:
    walls = np.array([10 + 0j, 11 + 0j])
    state = ParticleState(walls, np.array([0.5, 0.5]), capacity=2)
    state.add_column("extra", float)
    ids = state.insert(np.arange(5) + 0j, np.full(5, 1.0), np.arange(1, 6, dtype=float))
    assert list(ids) == [0, 1, 2, 3, 4] and state.capacity >= 5
    state.extra[:] = np.arange(5) * 10
    state.alive[[1, 3]] = False
    state.compact()
    assert list(state.ids) == [0, 2, 4]
    assert list(state.pos.real) == [0, 2, 4]
    assert list(state.extra) == [0, 20, 40]
    assert list(state.inv_mass) == [1, 1 / 3, 1 / 5]
    assert list(state.pos_all[:2]) == list(walls)  # walls untouched
    more = state.insert(np.array([7 + 1j]), np.array([1.0]), np.array([1.0]))
    assert list(more) == [5] and state.extra[-1] == 0


def test_hash_depends_on_state_and_ignores_parked_particles() -> None:
    def build() -> ParticleState:
        s = ParticleState(np.empty(0, complex), np.empty(0), capacity=4)
        s.insert(np.array([0j, 1 + 0j, 2 + 0j]), np.ones(3), np.ones(3))
        return s

    a, b = build(), build()
    assert a.sha256() == b.sha256()
    b.vel[1] = 1e-15
    assert a.sha256() != b.sha256()
    b.vel[1] = 0
    b.alive[2] = False
    a.compact()
    a.alive[2] = False
    assert a.sha256() == b.sha256()


def test_the_declared_arrays_are_the_state_s_live_views_of_their_dtypes() -> None:
    """The attributes ParticleState declares (what a type checker trusts) are what it holds:
    arrays of the declared dtype over the live slots, through growth and compaction."""
    hints = typing.get_type_hints(ParticleState)
    arrays = {
        name: typing.get_args(typing.get_args(hint)[1])[0]
        for name, hint in hints.items()
        if typing.get_origin(hint) is np.ndarray
    }
    assert set(_FREE_COLUMNS) <= set(arrays)
    assert {name: np.dtype(_FREE_COLUMNS[name]) for name in _FREE_COLUMNS} == {
        name: np.dtype(arrays[name]) for name in _FREE_COLUMNS
    }
    assert set(SPIN_ARRAYS) <= set(arrays)
    for spinning in (False, True):
        state = ParticleState(np.array([5 + 0j]), np.array([0.5]), capacity=1)
        if spinning:
            state.spin(0.5)
        state.insert(np.arange(3) + 0j, np.ones(3), np.ones(3))
        state.alive[1] = False
        state.compact()
        for name, scalar in arrays.items():
            if name in SPIN_ARRAYS and not spinning:  # rotation off: no angular arrays
                assert not hasattr(state, name), name
                continue
            value = getattr(state, name)
            assert isinstance(value, np.ndarray) and value.dtype == scalar, name
            assert len(value) == (3 if name.endswith("_all") else 2), name
