"""Triggers: the next step each fires at."""

from __future__ import annotations

import pytest

from granflow.triggers import After, And, At, Or, Periodic, periodic_or_at


def firing(trigger, upto: int = 30) -> list[int]:
    return [s for s in range(upto) if trigger(s)]


def test_periodic_and_at() -> None:
    assert firing(Periodic(10)) == [0, 10, 20]
    assert firing(Periodic(10, phase=3)) == [3, 13, 23]
    assert firing(At([5, 2, 5])) == [2, 5]
    assert At([5]).next_step(6) is None


def test_combinations() -> None:
    assert firing(Or((Periodic(10), At([7])))) == [0, 7, 10, 20]
    assert firing(And((Periodic(4), Periodic(6)))) == [0, 12, 24]
    assert firing(Periodic(5) & After(12)) == [15, 20, 25]
    assert firing(periodic_or_at(every=15, at=[4])) == [0, 4, 15]
    assert (At([1]) & At([2])).next_step(0) is None


def test_bad_period() -> None:
    with pytest.raises(ValueError):
        Periodic(0)


def test_every_step_from() -> None:
    """Which triggers say they fire at every step from a step on: the run then calls their
    observers without asking; any other trigger (or one unsure) says no."""
    assert Periodic(1).every_step_from(0) and Periodic(1, phase=5).every_step_from(5)
    assert not Periodic(1, phase=5).every_step_from(4) and not Periodic(2).every_step_from(0)
    assert After(3).every_step_from(4) and not After(3).every_step_from(3)
    assert not At(range(100)).every_step_from(0)
    assert (Periodic(1) | At([7])).every_step_from(0) and not (
        Periodic(2) | At([7])
    ).every_step_from(0)
    assert (Periodic(1) & After(2)).every_step_from(3)
    assert not (Periodic(1) & After(2)).every_step_from(2)
    for trigger in (Periodic(1), After(3), Periodic(1) | At([7]), Periodic(1) & After(2)):
        for step in range(12):
            if trigger.every_step_from(step):  # then it does fire at each step from there
                assert all(trigger(s) for s in range(step, step + 30))
