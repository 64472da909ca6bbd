"""The one hookspec module: what plugins provide, and the run-level notifications.

Provider hooks return ``{name: class}``, or ``{name: "module:Class"}`` for a class that is
imported only when a scene uses it; the plugin manager merges them and refuses a name
registered twice. Notification hooks are called with whole objects once per run or event,
never per particle or contact.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:
    from .events import Event
    from .interfaces import ForceLaw, Integrator, Observer, Source, WallModel
    from .simulation import Simulation

PROJECT = "granflow"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def granflow_force_laws() -> dict[str, type[ForceLaw]]:
    """Force laws this plugin provides, by the name scenes use under ``[forces.NAME]``."""


@hookspec
def granflow_wall_models() -> dict[str, type[WallModel]]:
    """Wall models, by the name of ``[walls] model = NAME``."""


@hookspec
def granflow_integrators() -> dict[str, type[Integrator]]:
    """Integrators, by the name of ``[integrator] name = NAME``."""


@hookspec
def granflow_sources() -> dict[str, type[Source]]:
    """Sources and sinks, by the name of ``[sources.NAME]``."""


@hookspec
def granflow_observers() -> dict[str, type[Observer]]:
    """Observers, by the name of ``[observers.NAME]``."""


@hookspec
def granflow_recorders() -> dict[str, type[Observer]]:
    """Observers that ``granflow run`` adds unless ``--no-record``; each is also provided
    by ``granflow_observers``, under the same name."""


@hookspec
def granflow_run_started(simulation: Simulation) -> None:
    """A run is about to take its first step."""


@hookspec
def granflow_event(simulation: Simulation, event: Event) -> None:
    """An event happened (inserted, discharged, ...)."""


@hookspec
def granflow_run_ended(simulation: Simulation, summary: dict[str, Any]) -> None:
    """A run has ended; ``summary`` is what ``summary.json`` holds."""
