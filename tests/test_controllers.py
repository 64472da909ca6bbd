"""Controllers emit events and stop runs; observers only read, and the run holds them to it."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

import granflow
from granflow.cli import main
from granflow.errors import PluginError
from granflow.record.memory import MemoryRecord


def small(*overrides: str) -> granflow.Scene:
    return granflow.load_scene("small_hopper", ["particles.count=40", *overrides])


class Acting(granflow.Observer):
    """An observer that tries ``act`` in the hook ``hook``."""

    def __init__(self, hook: str, act: Callable[[granflow.Simulation], Any]) -> None:
        self.hook, self.act = hook, act
        self.trigger = granflow.Periodic(10)

    def start(self, simulation: granflow.Simulation) -> None:
        if self.hook == "start":
            self.act(simulation)

    def observe(self, simulation: granflow.Simulation) -> None:
        if self.hook == "observe":
            self.act(simulation)

    def on_event(self, simulation: granflow.Simulation, event: granflow.Event) -> None:
        if self.hook == "on_event" and event.type == "run_started":
            self.act(simulation)


ACTS: dict[str, tuple[str, Callable[[granflow.Simulation], Any]]] = {
    "emit": ("emit 'clog_started'", lambda sim: sim.emit("clog_started")),
    "stop": ("stop the run", lambda sim: sim.stop("seen enough")),
    "discharge": ("discharge particles", lambda sim: sim.discharge([0])),
    "insert": ("insert particles", lambda sim: sim.insert([0.0 + 50.0j], [1.0])),
    "walls": ("change the walls", lambda sim: sim.remove_wall_segments("gate")),
    "kick": ("kick particles", lambda sim: sim.kick([0], 1j)),
}


@pytest.mark.parametrize("hook", ["start", "observe", "on_event"])
@pytest.mark.parametrize("act", list(ACTS))
def test_an_observer_cannot_change_the_run(hook: str, act: str) -> None:
    what, call = ACTS[act]
    sim = granflow.Simulation(small(), observers=[Acting(hook, call)])
    with pytest.raises(PluginError) as info:
        sim.run(50)
    message = str(info.value)
    assert message.startswith(f"observer {__name__}.Acting cannot {what}: observers read")
    assert "Controller" in message and "\n" not in message
    assert sim.event_counts["clog_started"] == 0 and sim.event_counts["discharged"] == 0


def test_an_observer_may_publish_and_note() -> None:
    record = MemoryRecord(every=10)

    class Measuring(granflow.Observer):
        trigger = granflow.Periodic(20)

        def observe(self, simulation: granflow.Simulation) -> None:
            simulation.publish("height", {"top": float(simulation.state.pos.imag.max())})
            simulation.note("measured")

    sim = granflow.Simulation(small(), observers=[Measuring(), record])
    sim.run(100)
    assert len(record.measurements("height")) == 6  # steps 0, 20, ..., 100
    notes = [e for e in record.events() if e["type"] == "measured"]
    assert len(notes) == 6 and all(e["id"] is None for e in notes)


class Stopper(granflow.Controller):
    """Ends the run at ``at`` with an event before it, and answers every note with one."""

    def __init__(self, at: int) -> None:
        self.trigger = granflow.At([at])
        self.heard: list[str] = []

    def control(self, simulation: granflow.Simulation) -> None:
        simulation.emit("enough")
        simulation.stop("enough seen")

    def on_event(self, simulation: granflow.Simulation, event: granflow.Event) -> None:
        self.heard.append(event.type)
        if event.id is None:  # a note an observer made: a controller may still act on it
            simulation.emit("noted")


class ControllerPlugin:
    @granflow.hookimpl
    def granflow_controllers(self) -> dict[str, type]:
        return {"stopper": Stopper}


def test_a_controller_emits_and_stops_before_the_observers_see_the_step() -> None:
    manager = granflow.PluginManager()
    manager.register(ControllerPlugin())
    record = MemoryRecord(every=30)

    class Noting(granflow.Observer):
        trigger = granflow.At([30])

        def observe(self, simulation: granflow.Simulation) -> None:
            simulation.note("looked")

    scene = small("controllers.stopper.at=60")
    sim = granflow.Simulation(scene, manager, observers=[Noting(), record])
    (stopper,) = sim.controllers
    assert isinstance(stopper, Stopper)
    sim.run(200)
    summary = sim.finish()
    assert sim.step == 60 and summary["stopped"] == "enough seen"
    kinds = [(e["type"], e["step"]) for e in record.events()]
    assert kinds.index(("enough", 60)) < kinds.index(("run_stopped", 60))
    assert ("looked", 30) in kinds and ("noted", 30) in kinds
    frames = [f.step for f in record.frames()]
    assert frames == [0, 30, 60]  # the observers saw step 60, after the controller
    assert "enough" in stopper.heard and "run_ended" in stopper.heard


def test_the_clog_controller_is_a_controller_not_an_observer() -> None:
    sim = granflow.Simulation(small("controllers.clogs.quiet=0.3"))
    assert [type(c).__name__ for c in sim.controllers] == ["ClogController"]
    with pytest.raises(granflow.SceneError) as info:
        granflow.Simulation(small("observers.clogs.quiet=0.3"))
    assert info.value.field == "observers.clogs"
    assert "unknown observer" in info.value.reason and "density" in info.value.reason


def test_plugins_lists_the_controllers(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plugins"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.split() == ["controller", "clogs"] for line in lines)
    assert main(["plugins", "clogs"]) == 0
    assert "clogs (controller: granflow_builtins.controllers.ClogController)" in (
        capsys.readouterr().out
    )
