"""A contact batch's accumulators are its own arrays: force laws write into them in place;
every contact group keeps its list and fills the fields the batch declares."""

from __future__ import annotations

import numpy as np
import pytest

import granflow


@pytest.fixture
def pairs() -> granflow.ContactBatch:
    sim = granflow.Simulation(granflow.load_scene("small_hopper"))
    sim.run(200)
    assert sim.engine.pairs.size
    return sim.engine.pairs


@pytest.mark.parametrize("name", ["fn", "ft"])
def test_an_accumulator_cannot_be_replaced(pairs: granflow.ContactBatch, name: str) -> None:
    with pytest.raises(AttributeError) as err:
        setattr(pairs, name, np.zeros(pairs.size, pairs.real))
    assert str(err.value) == (
        f"contacts.{name} was replaced by another array: a force law writes into fn and ft in "
        f"place (contacts.{name} += f, or out=contacts.{name})"
    )


def test_the_accumulators_are_written_in_place(pairs: granflow.ContactBatch) -> None:
    fn, ft = pairs.fn, pairs.ft
    fn_before, ft_before = fn.copy(), ft.copy()
    pairs.fn += np.ones(pairs.size)  # in double, rounded into the group's precision
    np.subtract(pairs.ft, 1.0, out=pairs.ft)
    assert pairs.fn is fn and pairs.ft is ft
    assert np.array_equal(fn, fn_before + 1.0) and np.array_equal(ft, ft_before - 1.0)


def test_a_contact_group_implements_the_list_and_the_update() -> None:
    assert granflow.ContactBatch.__abstractmethods__ == {
        "rebuild",
        "update",
        "list_arrays",
        "restore_list",
    }


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_every_group_fills_the_declared_fields(dtype: str) -> None:
    """n, vn and vt (declared by ContactBatch, set by each group's update) are the group's
    arrays of its length and precision, for pairs and line walls alike."""
    overrides = ['walls.model="line_wall"', f'numerics.dtype="{dtype}"']
    sim = granflow.Simulation(granflow.Scene.load("small_hopper", overrides, ["walls.diameters"]))
    sim.run(1500)
    groups = sim.engine.contact_groups
    assert [type(g).__name__ for g in groups] == ["PairContacts", "LineContacts"]
    for group in groups:
        assert group.size
        assert group.n.dtype == group.complex and len(group.n) == group.size
        for field in (group.vn, group.vt):
            assert field.dtype == group.real and len(field) == group.size
