"""The run's events reach every plugin, and the record, in the order of their ids."""

from __future__ import annotations

from pathlib import Path

import granflow
from granflow.record.reader import read_record


def test_the_record_holds_the_events_in_order(tmp_path: Path) -> None:
    """In a narrow outlet with a short clog ``quiet`` the clogs controller answers a discharge
    with ``clog_ended`` while the discharge is being delivered: the record still holds every
    event after the one before it, ids strictly increasing and steps never falling."""
    scene = granflow.load_scene(
        "small_hopper",
        ["hopper.outlet=5", "controllers.clogs.quiet=0.02", "observers.mcap.frames_every=1000"],
    )
    sim = granflow.Simulation(scene, output_dir=tmp_path)
    sim.run()
    sim.finish()
    events = list(read_record(tmp_path / "run.mcap").events())
    ours = [e for e in events if e["id"] is not None]
    assert sum(e["type"] == "clog_ended" for e in ours) >= 5  # answered discharges
    ids = [e["id"] for e in ours]
    assert ids == list(range(len(ids))), ids
    steps = [e["step"] for e in events]
    assert steps == sorted(steps)


class Answering(granflow.Controller):
    """Answers every discharge with an event of its own, noting what had been delivered."""

    def __init__(self) -> None:
        self.answers: list[tuple[int | None, int]] = []  # (its id, events seen by then)
        self.watch: Watching | None = None

    def on_event(self, simulation: granflow.Simulation, event: granflow.Event) -> None:
        if event.type == "discharged":
            answer = simulation.emit("answer", since=event.id)
            assert simulation.event_counts["answer"] == len(self.answers) + 1  # counted now
            assert self.watch is not None
            self.answers.append((answer.id, len(self.watch.seen)))


class Watching(granflow.Observer):
    def __init__(self) -> None:
        self.seen: list[granflow.Event] = []

    def on_event(self, simulation: granflow.Simulation, event: granflow.Event) -> None:
        self.seen.append(event)


class AnsweringPlugin:
    @granflow.hookimpl
    def granflow_controllers(self) -> dict[str, type]:
        return {"answering": Answering}


def test_an_event_emitted_during_a_delivery_waits_for_it() -> None:
    """A controller's answer to a discharge has the next id and is counted at once, but is
    delivered only once every plugin has heard of the discharge (the observers, called after
    the controllers, had not yet): every observer hears the events in id order."""
    manager = granflow.PluginManager()
    manager.register(AnsweringPlugin())
    scene = granflow.load_scene("small_hopper", ["scene.steps=5000", "controllers.answering={}"])
    watch = Watching()
    sim = granflow.Simulation(scene, manager, observers=[watch])
    (answering,) = sim.controllers
    answering.watch = watch
    sim.run()
    seen = [e for e in watch.seen if e.id is not None]
    assert [e.id for e in seen] == list(range(len(seen)))
    answers = [e for e in seen if e.type == "answer"]
    assert len(answers) == len(answering.answers) >= 3
    for answer, (answer_id, seen_by_then) in zip(answers, answering.answers, strict=True):
        assert answer.id == answer_id
        assert seen[seen_by_then - 1].id < answer.data["since"]  # not even the discharge yet
        assert seen[answer.id - 1].id == answer.data["since"]  # then right after it
