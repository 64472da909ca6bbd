"""The one hookspec module: what a plugin provides to granflow.

Every hook is a *provider*: it takes no argument and returns ``{name: class}`` (or
``{name: "module:Class"}``, a reference imported only when a scene first uses the name). A
plugin implements any subset of them with ``@granflow.hookimpl``; a function named
``granflow_*`` that matches no hook here is refused when the plugin is registered.

When they are called: each time the registry of their kind is read
(``PluginManager.registry(kind)``): when a scene is built (``granflow.build``), when
``granflow run`` looks up its recorders, and by ``granflow plugins``. They must therefore be
cheap and side-effect free: return the mapping, import nothing heavy.

Order: the plugin manager merges the mappings of every registered plugin in registration
order (entry points in the order ``importlib.metadata`` lists them, then plugins registered
by hand). A name provided by two plugins with two different classes is refused, naming both
plugins; the same class under the same name twice is harmless.

What runs during a run is not a hook: the classes provided here are instantiated from the
scene's tables (``[forces.NAME]``, ``[sources.NAME]``, ``[controllers.NAME]``,
``[observers.NAME]``, ...) and called by the step loop through their base classes in
``granflow.interfaces`` (``Observer.start``, ``observe``, ``on_event``, ``end``;
``Source.apply``; ``Controller.control``; ...). Observers are the one channel for watching a
run, since they come with the scene, take parameters and run on triggers; there are no
run-level notification hooks beside them. Observers only read: the run refuses an event, a
stop or a change of particles or walls from one (``PluginError``); controllers emit events
and stop runs, sources insert and remove particles.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from .interfaces import Controller, ForceLaw, Integrator, Observer, Source, WallModel

PROJECT = "granflow"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def granflow_force_laws() -> dict[str, type[ForceLaw]]:
    """Force laws, by the name a scene uses under ``[forces.NAME]``.

    Each class subclasses ``granflow.ForceLaw``; its ``__init__`` parameters are the table's
    keys. Read when a scene with a ``[forces]`` table is built."""


@hookspec
def granflow_wall_models() -> dict[str, type[WallModel]]:
    """Wall models, by the name of ``[walls] model = NAME``.

    Each subclasses ``granflow.WallModel``; the ``[walls]`` table's other keys are its
    parameters. Read when a scene with walls is built."""


@hookspec
def granflow_integrators() -> dict[str, type[Integrator]]:
    """Integrators, by the name of ``[integrator] name = NAME``.

    Each subclasses ``granflow.Integrator``. Read when any scene is built."""


@hookspec
def granflow_sources() -> dict[str, type[Source]]:
    """Sources and sinks, by the name of ``[sources.NAME]``.

    Each subclasses ``granflow.Source``. Read when a scene with a ``[sources]`` table is
    built."""


@hookspec
def granflow_controllers() -> dict[str, type[Controller]]:
    """Controllers, by the name of ``[controllers.NAME]``.

    Each subclasses ``granflow.Controller``: it may emit events and stop the run, which an
    observer may not. Read when a scene with a ``[controllers]`` table is built."""


@hookspec
def granflow_observers() -> dict[str, type[Observer]]:
    """Observers, by the name of ``[observers.NAME]``.

    Each subclasses ``granflow.Observer``, which reads the run and never changes it. Read
    when a scene with an ``[observers]`` table is built."""


@hookspec
def granflow_recorders() -> dict[str, type[Observer]]:
    """Observers that ``granflow run`` adds to a scene unless ``--no-record``.

    Each is also provided by ``granflow_observers`` under the same name. Read by ``granflow
    run`` before it builds the scene; a recorder whose class cannot be imported is left out
    with a one-line warning."""
