"""The run plans its plugins' triggers: each trigger is asked for its next step when the run
starts or goes on and after each step it fires at, never at the steps where only others
fire, and the plugins are served at the steps their triggers name."""

from __future__ import annotations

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
