"""The plugins a run services: its sources and observers, each made from its scene table
(``[sources.NAME]``, ``[observers.NAME]``) and called at the steps its trigger names, at
every event and at the run's start and end.

At a step they are called in a fixed order: the sources, then the observers, each kind in
the scene's order (observers handed to the simulation in Python come after the scene's).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .build import create_plugins
from .events import Event
from .interfaces import Observer, Source
from .plugins import PluginManager
from .scene import Scene

if TYPE_CHECKING:
    from .simulation import Simulation

NEVER = 2**62  # the step of a trigger that never fires again


class Operations:
    """The run's sources and observers, and what a checkpoint keeps of them: each source's
    state under its scene name (``sources.NAME``)."""

    def __init__(self, scene: Scene, plugins: PluginManager, observers: list[Observer]) -> None:
        sources = create_plugins(plugins, "source", scene.table("sources"), "sources")
        named = create_plugins(plugins, "observer", scene.table("observers"), "observers")
        self.sources: list[Source] = list(sources.values())
        self.observers: list[Observer] = [*named.values(), *observers]
        self._stateful = {f"sources.{name}": source for name, source in sources.items()}
        self._host: Simulation | None = None

    def bind(self, host: Simulation) -> None:
        """Bind every plugin to the simulation it serves (once, before anything runs)."""
        self._host = host
        for source in self.sources:
            source.bind(host)
        for observer in self.observers:
            observer.bind(host)

    def next_due(self, step: int) -> int:
        """The first step >= ``step`` at which some trigger fires."""
        due = [
            n
            for item in (*self.sources, *self.observers)
            if item.trigger is not None and (n := item.trigger.next_step(step)) is not None
        ]
        return min(due, default=NEVER)

    def service(self, step: int, sources: bool = True) -> None:
        """Call every plugin whose trigger fires at ``step`` (the sources only if asked)."""
        host = self._host
        for source in self.sources if sources else ():
            if source.trigger is not None and source.trigger(step):
                source.apply(host)
        for observer in self.observers:
            if observer.trigger is not None and observer.trigger(step):
                observer.observe(host)

    def deliver(self, event: Event) -> None:
        """Hand ``event`` to every source and observer."""
        host = self._host
        for source in self.sources:
            source.on_event(host, event)
        for observer in self.observers:
            observer.on_event(host, event)

    def publish(self, topic: str, values: dict[str, Any]) -> None:
        """Hand a measurement to every observer (recorders keep them)."""
        for observer in self.observers:
            observer.on_publish(self._host, topic, values)

    def start(self) -> None:
        """Tell the observers the run starts."""
        for observer in self.observers:
            observer.start(self._host)

    def end(self, summary: dict[str, Any]) -> None:
        """Tell the observers the run has ended, with its summary."""
        for observer in self.observers:
            observer.end(self._host, summary)

    # -- checkpoints -------------------------------------------------------------------------
    def checkpoint_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(JSON-able fields, arrays): each stateful plugin's state by its scene name."""
        return {name: plugin.checkpoint_state() for name, plugin in self._stateful.items()}, {}

    def restore_state(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Inverse of ``checkpoint_state``."""
        for name, plugin in self._stateful.items():
            plugin.restore_state(meta[name])
