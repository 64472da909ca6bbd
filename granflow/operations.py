"""The plugins a run services: its sources, controllers and observers, each made from its
scene table (``[sources.NAME]``, ``[controllers.NAME]``, ``[observers.NAME]``) and called at
the steps its trigger names, at every event and at the run's start and end.

At a step they are called in a fixed order: the sources, then the controllers, then the
observers, each kind in the scene's order (observers handed to the simulation in Python
come after the scene's). While an observer's hook runs, ``reading`` names it, so that the
run can refuse what only controllers and sources may do.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .build import create_plugins
from .events import Event
from .interfaces import Controller, Observer, Source
from .plugins import PluginManager
from .scene import Scene

if TYPE_CHECKING:
    from .simulation import Simulation

NEVER = 2**62  # the step of a trigger that never fires again


class Operations:
    """The run's sources, controllers and observers, and what a checkpoint keeps of them:
    each source's state under its scene name (``sources.NAME``)."""

    def __init__(self, scene: Scene, plugins: PluginManager, observers: list[Observer]) -> None:
        sources = create_plugins(plugins, "source", scene.table("sources"), "sources")
        controllers = create_plugins(
            plugins, "controller", scene.table("controllers"), "controllers"
        )
        named = create_plugins(plugins, "observer", scene.table("observers"), "observers")
        self.sources: list[Source] = list(sources.values())
        self.controllers: list[Controller] = list(controllers.values())
        self.observers: list[Observer] = [*named.values(), *observers]
        self._stateful = {f"sources.{name}": source for name, source in sources.items()}
        self.reading: Observer | None = None  # the observer whose hook is running
        self._host: Simulation | None = None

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

    def bind(self, host: Simulation) -> None:
        """Bind every plugin to the simulation it serves (once, before anything runs)."""
        self._host = host
        for plugin in (*self.sources, *self.controllers):
            plugin.bind(host)
        self._each_observer(lambda observer: observer.bind(host))

    def next_due(self, step: int) -> int:
        """The first step >= ``step`` at which some trigger fires."""
        due = [
            n
            for item in (*self.sources, *self.controllers, *self.observers)
            if item.trigger is not None and (n := item.trigger.next_step(step)) is not None
        ]
        return min(due, default=NEVER)

    def service(self, step: int, acting: bool = True) -> None:
        """Call every plugin whose trigger fires at ``step`` (the sources and controllers
        only if ``acting``)."""
        host = self._host
        for source in self.sources if acting else ():
            if source.trigger is not None and source.trigger(step):
                source.apply(host)
        for controller in self.controllers if acting else ():
            if controller.trigger is not None and controller.trigger(step):
                controller.control(host)
        try:
            for observer in self.observers:
                if observer.trigger is not None and observer.trigger(step):
                    self.reading = observer
                    observer.observe(host)
        finally:
            self.reading = None

    def deliver(self, event: Event) -> None:
        """Hand ``event`` to every source, controller and observer."""
        host, outer = self._host, self.reading
        self.reading = None  # they may act, even on a note an observer made
        try:
            for plugin in (*self.sources, *self.controllers):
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
    def checkpoint_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(JSON-able fields, arrays): each stateful plugin's state by its scene name."""
        return {name: plugin.checkpoint_state() for name, plugin in self._stateful.items()}, {}

    def restore_state(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``checkpoint_state``."""
        for name, plugin in self._stateful.items():
            plugin.restore_state(meta[name])
