"""The one hookspec module: what a plugin provides to granflow.

Every hook is a *provider*: it takes no argument and returns ``{name: class}`` (or
``{name: "module:Class"}``, a reference imported only when a scene first uses the name), or,
for ``granflow_lammps_mappings``, read by the LAMMPS exporter alone, ``{class: function}``;
``granflow_force_models`` and ``granflow_closed_forms`` are read by ``granflow compare``. A
plugin implements any subset of them with ``@granflow.hookimpl``, and each implementation is
verified against its spec here when the plugin is registered: one whose name matches no hook
here (a misspelling, even marked ``optionalhook``), one that takes an argument its spec does
not have, and a ``granflow_*`` function left without the marker are refused, in one line
naming the plugin.

When the ``{name: class}`` hooks are called: once when the plugin is registered, to check
that every class provided subclasses its kind's base class in ``granflow.interfaces`` and
implements its abstract methods (a reference is checked when it is imported), and each time
the registry of their kind is read (``PluginManager.registry(kind)``): when a scene is built
(``granflow.build``), when ``granflow run`` looks up its recorders, and by ``granflow
plugins``. They must therefore be cheap and side-effect free: return the mapping, import
nothing heavy.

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

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:
    from .interfaces import Controller, ForceLaw, Integrator, Observer, Source, WallModel

PROJECT = "granflow"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def granflow_force_laws() -> dict[str, type[ForceLaw] | str]:
    """Force laws, by the name a scene uses under ``[forces.NAME]``.

    Each class subclasses ``granflow.ForceLaw``; its ``__init__`` parameters are the table's
    keys. Read when a scene with a ``[forces]`` table is built."""


@hookspec
def granflow_wall_models() -> dict[str, type[WallModel] | str]:
    """Wall models, by the name of ``[walls] model = NAME``.

    Each subclasses ``granflow.WallModel``; the ``[walls]`` table's other keys are its
    parameters. Read when a scene with walls is built."""


@hookspec
def granflow_integrators() -> dict[str, type[Integrator] | str]:
    """Integrators, by the name of ``[integrator] name = NAME``.

    Each subclasses ``granflow.Integrator``. Read when any scene is built."""


@hookspec
def granflow_sources() -> dict[str, type[Source] | str]:
    """Sources and sinks, by the name of ``[sources.NAME]``.

    Each subclasses ``granflow.Source``. Read when a scene with a ``[sources]`` table is
    built."""


@hookspec
def granflow_controllers() -> dict[str, type[Controller] | str]:
    """Controllers, by the name of ``[controllers.NAME]``.

    Each subclasses ``granflow.Controller``: it may emit events and stop the run, which an
    observer may not. Read when a scene with a ``[controllers]`` table is built."""


@hookspec
def granflow_observers() -> dict[str, type[Observer] | str]:
    """Observers, by the name of ``[observers.NAME]``.

    Each subclasses ``granflow.Observer``, which reads the run and never changes it. Read
    when a scene with an ``[observers]`` table is built."""


@hookspec
def granflow_recorders() -> dict[str, type[Observer] | str]:
    """Observers that ``granflow run`` adds to a scene unless ``--no-record``: subclasses of
    ``granflow.Recorder`` (a ``granflow.LiveRecorder`` if ``--view`` may stream it).

    Each is also provided by ``granflow_observers`` under the same name. Read by ``granflow
    run`` before it builds the scene; a recorder whose class cannot be imported is left out
    with a one-line warning."""


@hookspec
def granflow_lammps_mappings() -> dict[type, Callable[..., Any]]:
    """How plugin classes are written for LAMMPS (``granflow export lammps``): ``{class:
    function}``, each function giving an instance's part (``granflow.export.lammps_model``):

    - a force law: ``function(law) -> LammpsContact``, its share of the pair model;
    - a wall model: ``function(model, walls) -> FrozenDiscs``, the ``WallSet`` it built as
      frozen atoms;
    - an integrator: ``function(integrator) -> str``, the style of the LAMMPS fix that
      integrates as it does ("nve");
    - a source: ``function(source) -> Evaporate``, a deletion of fallen particles.

    A function raises ``NotExpressible(param, value, reason)`` for a parameter LAMMPS cannot
    express. A class without a mapping of its own exports as its nearest base class with one
    does (a subclass of a built-in as the built-in); one with none is refused by the exporter,
    naming its scene field and class. A class mapped by two plugins with two different
    functions is refused, naming both. Read only by the exporter: import the mapping module in
    the hook's body, so that a run never imports ``granflow.export``."""


@hookspec
def granflow_force_models() -> dict[str, dict[str, Any]]:
    """Named force models for ``granflow compare MODEL``: ``{name: tables}``, each what a
    model file holds: a ``forces`` table (``{law: {param: value}}``) and optionally an
    ``integrator`` and a ``numerics`` table. Read by ``granflow compare`` alone, which
    checks each model as a scene would be checked when it is named."""


@hookspec
def granflow_closed_forms() -> dict[str, Callable[..., Any]]:
    """Closed forms of a head-on collision, for ``granflow compare``'s two-disc case:
    ``{name: function(laws, m_eff, speed) -> ClosedForm | None}``, ``laws`` the model's
    force laws as built (``ForceLaw`` instances, in the scene's order), ``m_eff`` the pair's
    reduced mass and ``speed`` the impact speed; a function returns a
    ``granflow.compare.ClosedForm`` (contact time, restitution, whether energy is kept)
    where it knows the answer for exactly those laws, else None. The first answer, in
    registration order, is used. Read only by ``granflow compare``: import what the
    functions need in the hook's body."""
