"""The plugins a run services: its sources, controllers and observers, each made from its
scene table (``[sources.NAME]``, ``[controllers.NAME]``, ``[observers.NAME]``) and called at
the steps its trigger names, at every event and at the run's start and end.

At a step they are called in a fixed order: the sources, then the controllers, then the
observers, each kind in the scene's order (observers handed to the simulation in Python
come after the scene's). While an observer's hook runs, ``reading`` names it, so that the
run can refuse what only controllers and sources may do. Each trigger is asked for its next
step when the run plans (as it starts, and each time it is asked to go on) and after each
step it fires at, so that the loop pays nothing for the plugins that are not due. An
observer whose trigger fires at every step from the plan on (``Trigger.every_step_from``) is
not asked again: the run calls it after each step at which nothing else is due
(``observe_every_step``), and it is served with the others at the steps they are due.

A checkpoint keeps the state of every plugin the scene names, under its name. It is taken
between steps or from an observer's hook (a recorder's), never while the sources and the
controllers act; it says which observers had already seen its step. On a resumed run every
plugin gets its state back, except an observer whose table changed; the observers that had
seen the resume step with a state to carry do not see it again, while the others, which
start anew (a recorder's new record, an observer added on resuming), do.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .build import create_plugins
from .errors import GranflowError
from .events import Event
from .interfaces import Controller, Observer, Source
from .plugins import PluginManager
from .scene import Scene
from .triggers import Trigger

if TYPE_CHECKING:
    from .simulation import Simulation

NEVER = 2**62  # the step of a trigger that never fires again


def _first(trigger: Trigger | None, step: int) -> int:
    """The first step >= ``step`` at which ``trigger`` fires (NEVER for none)."""
    if trigger is None:
        return NEVER
    due = trigger.next_step(step)
    return NEVER if due is None else due


class Operations:
    """The run's sources, controllers and observers, serving ``host``, and what a
    checkpoint keeps of them: each named plugin's state under its scene name
    (``sources.NAME``, ...)."""

    def __init__(
        self, scene: Scene, plugins: PluginManager, observers: list[Observer], host: Simulation
    ) -> None:
        sources = create_plugins(plugins, "source", scene.table("sources"), "sources")
        controllers = create_plugins(
            plugins, "controller", scene.table("controllers"), "controllers"
        )
        named = create_plugins(plugins, "observer", scene.table("observers"), "observers")
        self.sources: list[Source] = list(sources.values())
        self.controllers: list[Controller] = list(controllers.values())
        self.observers: list[Observer] = [*named.values(), *observers]
        kinds = {"sources": sources, "controllers": controllers, "observers": named}
        self._named: dict[str, Source | Controller | Observer] = {
            f"{section}.{name}": plugin
            for section, plugins_of in kinds.items()
            for name, plugin in plugins_of.items()
        }
        self._tables = {f"{s}.{n}": t for s in kinds for n, t in scene.table(s).items()}
        self.reading: Observer | None = None  # the observer whose hook is running
        self._acting = False  # sources and controllers are being serviced
        self._observing: int | None = None  # index of the observer being serviced
        self._caught_up: set[int] = set()  # observers that saw the resume step before
        self._host = host
        self._scheduled: list[Source | Controller | Observer] = []  # in the order served
        self._due: list[int] = []  # the next step each fires at
        self._next = NEVER  # the first of them, leaving out the observers due at every step
        self._every: list[tuple[int, Observer]] = []  # those, with their index in observers
        self._others: list[int] = []  # the indices into _due of the rest

    def _each_observer(self, call: Callable[[Observer], object]) -> None:
        """``call`` each observer with ``reading`` naming it (restored after: a publish
        reaches the others from inside one observer's hook)."""
        outer = self.reading
        try:
            for observer in self.observers:
                self.reading = observer
                call(observer)
        finally:
            self.reading = outer

    def _actors(self) -> list[Source | Controller]:
        """The sources, then the controllers: the plugins that may change the run."""
        return [*self.sources, *self.controllers]

    def bind(self) -> None:
        """Bind every plugin to the simulation it serves (once, before anything runs)."""
        host = self._host
        for plugin in self._actors():
            plugin.bind(host)
        self._each_observer(lambda observer: observer.bind(host))

    def plan(self, step: int) -> None:
        """Read every plugin's trigger: the first step >= ``step`` at which each fires (the
        run plans when it starts and each time it is asked to go on, so that observers
        appended in between are seen)."""
        self._scheduled = [*self.sources, *self.controllers, *self.observers]
        self._due = [_first(plugin.trigger, step) for plugin in self._scheduled]
        acting = len(self.sources) + len(self.controllers)
        self._every = [
            (k, observer)
            for k, observer in enumerate(self.observers)
            if observer.trigger is not None and observer.trigger.every_step_from(step)
        ]
        every = {acting + k for k, _ in self._every}
        self._others = [k for k in range(len(self._due)) if k not in every]
        self._next = min((self._due[k] for k in self._others), default=NEVER)

    @property
    def next_due(self) -> int:
        """The first step, from the one planned for, at which some trigger fires, leaving
        out the observers due at every step."""
        return self._next

    @property
    def every_step(self) -> bool:
        """Whether some observers are due at every step (``observe_every_step``)."""
        return bool(self._every)

    def observe_every_step(self) -> None:
        """Call the observers due at every step, at a step where nothing else is due (the
        run's loop does, between the steps it services)."""
        host = self._host
        try:
            for k, observer in self._every:
                self.reading, self._observing = observer, k
                observer.observe(host)
        finally:
            self.reading, self._observing = None, None

    def service(self, step: int, resumed: bool = False) -> None:
        """Call every plugin whose trigger fires at ``step`` (sources, then controllers,
        then observers), and plan each one's next step; at a resumed run's first step, only
        the observers that had not seen it."""
        if step != self._next and not self._every:
            return
        host, due, acting = self._host, self._due, len(self.sources) + len(self.controllers)
        self._acting = not resumed
        try:
            for k in range(acting):
                if due[k] == step:
                    plugin = self._scheduled[k]
                    due[k] = _first(plugin.trigger, step + 1)
                    if resumed:
                        continue
                    if k < len(self.sources):
                        self.sources[k].apply(host)
                    else:
                        self.controllers[k - len(self.sources)].control(host)
        finally:
            self._acting = False
        try:
            for k in range(acting, len(due)):
                if due[k] <= step:  # == but for an observer due at every step
                    observer = self.observers[k - acting]
                    due[k] = _first(observer.trigger, step + 1)
                    if resumed and id(observer) in self._caught_up:
                        continue
                    self.reading, self._observing = observer, k - acting
                    observer.observe(host)
        finally:
            self.reading, self._observing = None, None
            if self._caught_up:
                self._caught_up = set()  # from now on every observer sees every step
            self._next = min((due[k] for k in self._others), default=NEVER)

    def deliver(self, event: Event) -> None:
        """Hand ``event`` to every source, controller and observer."""
        host, outer = self._host, self.reading
        self.reading = None  # they may act, even on a note an observer made
        try:
            for plugin in self._actors():
                plugin.on_event(host, event)
        finally:
            self.reading = outer
        self._each_observer(lambda observer: observer.on_event(host, event))

    def publish(self, topic: str, values: dict[str, Any]) -> None:
        """Hand a measurement to every observer (recorders keep them)."""
        self._each_observer(lambda observer: observer.on_publish(self._host, topic, values))

    def start(self) -> None:
        """Tell the observers the run starts."""
        self._each_observer(lambda observer: observer.start(self._host))

    def end(self, summary: dict[str, Any]) -> None:
        """Tell the observers the run has ended, with its summary."""
        self._each_observer(lambda observer: observer.end(self._host, summary))

    # -- checkpoints -------------------------------------------------------------------------
    def _seen(self) -> list[Observer]:
        """The observers that have seen the present step (all, between steps)."""
        if self._acting:
            raise GranflowError(
                "a checkpoint is taken between steps or by an observer, not while the "
                "sources and controllers act"
            )
        if self._observing is None:
            return list(self.observers)
        before = self.observers[: self._observing]
        return before + [o for o in self.observers if id(o) in self._caught_up]

    def checkpoint_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(JSON-able fields, arrays): each named plugin's table and state, its arrays
        apart (``NAME.KEY``), and the observers that had seen this step."""
        seen = {id(o) for o in self._seen()}
        meta: dict[str, Any] = {"plugins": {}, "observed": []}
        arrays: dict[str, np.ndarray] = {}
        for name, plugin in self._named.items():
            state = plugin.checkpoint_state()
            kept = {k: v for k, v in state.items() if isinstance(v, np.ndarray)}
            arrays |= {f"{name}.{key}": value for key, value in kept.items()}
            fields = {k: v for k, v in state.items() if k not in kept}
            meta["plugins"][name] = {
                "table": self._tables[name],
                "state": fields,
                "arrays": list(kept),
            }
            if name.startswith("observers.") and id(plugin) in seen:
                meta["observed"].append(name)
        return meta, arrays

    def restore_state(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``checkpoint_state``; a plugin the checkpoint lacks, or an observer
        whose table changed, starts anew."""
        for name, plugin in self._named.items():
            saved = meta["plugins"].get(name)
            if saved is None or saved["table"] != json.loads(json.dumps(self._tables[name])):
                continue
            state = saved["state"] | {key: arrays[f"{name}.{key}"] for key in saved["arrays"]}
            plugin.restore_state(state)
            if name in meta["observed"] and state:  # it has seen the resume step
                self._caught_up.add(id(plugin))
