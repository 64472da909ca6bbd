"""A contact batch's accumulators are its own arrays: force laws write into them in place."""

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
