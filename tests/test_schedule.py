"""The run plans its plugins' triggers: each trigger is asked for its next step when the run
starts or goes on and after each step it fires at, never at the steps where only others
fire, and the plugins are served at the steps their triggers name."""

from __future__ import annotations

import pytest

import granflow
from granflow.triggers import Periodic, Trigger


class CountedPeriodic(Periodic):
    """A Periodic trigger that counts how often it is asked."""

    asked = 0

    def next_step(self, step: int) -> int:
        CountedPeriodic.asked += 1
        return super().next_step(step)


class Seen(granflow.Observer):
    """Keeps the steps it observed."""

    def __init__(self, trigger: Trigger | None) -> None:
        self.trigger = trigger
        self.steps: list[int] = []

    def observe(self, simulation: granflow.Simulation) -> None:
        self.steps.append(simulation.step)


def gas() -> granflow.Simulation:
    return granflow.Simulation(granflow.load_scene("two_discs", ["scene.steps=100000"]))


def test_plugins_are_served_at_their_steps_and_asked_only_when_due() -> None:
    every_3, every_7 = Seen(Periodic(3)), Seen(CountedPeriodic(7))
    sim = gas()
    sim.observers.extend([every_3, every_7])
    CountedPeriodic.asked = 0
    sim.run(700)
    assert every_3.steps == list(range(0, 701, 3))
    assert every_7.steps == list(range(0, 701, 7))
    # once when the run plans, once after each step it fired at; not at every third step
    assert CountedPeriodic.asked == 1 + len(every_7.steps) + 1


def test_an_observer_appended_between_runs_is_served_from_the_next_run_on() -> None:
    sim = gas()
    sim.run(50)
    late = Seen(Periodic(10))
    sim.observers.append(late)
    sim.run(50)
    assert late.steps == [60, 70, 80, 90, 100]
    never = Seen(None)
    sim.observers.append(never)
    sim.run(10)
    assert never.steps == [] and late.steps[-1] == 110


class Emits(granflow.Observer):
    """Tries to emit an event at its fifth step."""

    trigger = Periodic(1)

    def observe(self, simulation: granflow.Simulation) -> None:
        if simulation.step == 5:
            simulation.emit("noise")


def test_observers_due_at_every_step_are_called_at_each_without_asking() -> None:
    """An observer whose trigger fires at every step is called after each step, in its
    place among the observers due at the same step, with the step and time of that step;
    (``late`` is, from the run that first plans it at a step it fires at every step from)."""
    order: list[tuple[int, str]] = []

    class Logged(Seen):
        def __init__(self, trigger: Trigger, name: str) -> None:
            super().__init__(trigger)
            self.name = name

        def observe(self, simulation: granflow.Simulation) -> None:
            super().observe(simulation)
            assert simulation.time == simulation.step * simulation.dt
            order.append((simulation.step, self.name))

    first, every_3 = Logged(Periodic(1), "first"), Logged(Periodic(3), "every_3")
    last, late = Logged(Periodic(1), "last"), Logged(Periodic(1, phase=40), "late")
    sim = gas()
    sim.observers.extend([first, every_3, last, late])
    sim.run(100)
    assert first.steps == last.steps == list(range(0, 101))
    assert every_3.steps == list(range(0, 101, 3)) and late.steps == list(range(40, 101))
    for step in range(0, 101, 3):
        at = [name for s, name in order if s == step]
        assert at == ["first", "every_3", "last"] + (["late"] if step >= 40 else [])
    sim.run(20)  # planned again: late is due at every step from here
    assert late.steps[-21:] == first.steps[-21:] == list(range(100, 121))


def test_an_observer_due_at_every_step_cannot_emit() -> None:
    sim = gas()
    sim.observers.append(Emits())
    with pytest.raises(granflow.errors.PluginError, match="Emits cannot emit 'noise'"):
        sim.run(10)


def test_a_trigger_due_at_every_step_is_asked_only_at_the_steps_served_for_others() -> None:
    every_1, every_7 = Seen(CountedPeriodic(1)), Seen(Periodic(7))
    sim = gas()
    sim.observers.extend([every_1, every_7])
    CountedPeriodic.asked = 0
    sim.run(700)
    assert every_1.steps == list(range(0, 701))
    # at the two plans (the run's start and its going on) and at each step served for
    # every_7 or the stability checks: not at the others
    period = sim._run.checks.trigger.period  # type: ignore[attr-defined]
    served = set(every_7.steps) | set(range(0, 701, period))
    assert len(served) < 150 and CountedPeriodic.asked == 2 + len(served)
