"""The registry from plugin classes to their LAMMPS parts, and the parts of a built scene.

The exporter knows LAMMPS, not granflow's plugins: every plugin package says how its classes
are written, as ``{class: function}`` from the ``granflow_lammps_mappings`` hook
(``granflow.hookspec``; the built-in plugins map theirs the same way), each function
giving an instance's part (``lammps_model``). What has no mapping, or a parameter its mapping
cannot express, is refused in one line naming the scene field and the plugin's class.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

from ..errors import PluginError, SceneError
from .lammps_model import Evaporate, FrozenDiscs, LammpsContact, NotExpressible, PairModel

if TYPE_CHECKING:
    from ..plugins import PluginManager
    from .exportable import Exportable

HOOK = "granflow_lammps_mappings"
P = TypeVar("P")  # the kind of part a mapping gives


def class_path(cls: type) -> str:
    """``module.Class``, to name a plugin's class in a refusal."""
    return f"{cls.__module__}.{cls.__qualname__}"


class LammpsMappings:
    """Plugin class -> the function that gives an instance's LAMMPS part, merged over every
    plugin's ``granflow_lammps_mappings``. A class without a mapping of its own takes that of
    its nearest base class with one, so that a subclass of a built-in exports as the built-in
    does; a class two plugins map with two different functions is refused, naming both."""

    def __init__(self, plugins: PluginManager) -> None:
        self._functions: dict[type, Callable[..., Any]] = {}
        owners: dict[type, str] = {}
        for owner, provided in plugins.provided(HOOK):
            for cls, function in provided.items():
                if self._functions.get(cls, function) is not function:
                    raise PluginError(
                        f"the LAMMPS mapping of {class_path(cls)} is provided by both "
                        f"{owners[cls]} and {owner}"
                    )
                self._functions[cls], owners[cls] = function, owner

    def part(
        self, plugin: object, table: str, field: str, value: Any, expected: type[P], *args: Any
    ) -> P:
        """``plugin``'s part, checked to be an ``expected``: the mapping of its class called
        with it and ``args``. A plugin without one is refused as ``field`` = ``value``, a
        parameter its mapping says LAMMPS cannot express as ``table.param``."""
        cls = type(plugin)
        path = class_path(cls)
        function = next((self._functions[k] for k in cls.__mro__ if k in self._functions), None)
        if function is None:
            reason = f"{path} has no LAMMPS equivalent: no LAMMPS mapping ({HOOK}) for it"
            raise SceneError(field, value, reason)
        try:
            part = function(plugin, *args)
        except NotExpressible as exc:
            raise SceneError(f"{table}.{exc.param}", exc.value, f"{path}: {exc.reason}") from None
        if not isinstance(part, expected):
            reason = f"{path}: its LAMMPS mapping gave a {type(part).__name__}, not "
            raise SceneError(field, value, reason + expected.__name__)
        return part


def force_model(sim: Exportable, mappings: LammpsMappings) -> PairModel:
    """The ``pair_style granular`` model composed from every force law's part."""
    tables = sim.scene.table("forces")
    registry = sim.plugins.registry("force_law")
    unused = list(tables)
    parts = []
    for law in sim.force_laws:  # in the order they run; the scene's order within a phase
        name = next((n for n in unused if registry.get(n) is type(law)), type(law).__name__)
        if name in unused:
            unused.remove(name)
        field = f"forces.{name}"
        part = mappings.part(law, field, field, tables.get(name), LammpsContact)
        parts.append((field, class_path(type(law)), part))
    return PairModel.compose(parts)


def wall_discs(sim: Exportable, mappings: LammpsMappings) -> FrozenDiscs | None:
    """What the scene's wall model says its discs are (None: the scene has no walls)."""
    walls = sim.walls
    if not len(walls.disc_pos) and not len(walls.seg_a):
        return None
    params = {k: v for k, v in sim.scene.table("walls").items() if k != "segments"}
    name = params.pop("model")
    model = sim.plugins.create("wall_model", name, params, "walls")
    discs = mappings.part(model, "walls", "walls.model", name, FrozenDiscs, walls)
    if len(discs.frictional) != sim.state.n_walls:
        flags, n = len(discs.frictional), sim.state.n_walls
        reason = f"{class_path(type(model))}: its mapping gave {flags} friction flags for {n} discs"
        raise SceneError("walls.model", name, reason)
    return discs


def integrator_fix(sim: Exportable, mappings: LammpsMappings) -> str:
    """The style of the LAMMPS fix that integrates as the scene's integrator does, spins
    included where the scene has ``[rotation]``: ``nve/sphere`` (velocity Verlet on both;
    ``disc`` gives it I = m r^2 / 2, as ``inertia = "disc"`` does, else I = 2 m r^2 / 5)."""
    name = sim.scene.table("integrator").get("name")
    style = mappings.part(sim.integrator, "integrator", "integrator.name", name, str)
    inertia = sim.scene.table("rotation").get("inertia")
    if inertia is None:
        return style
    if style != "nve":
        reason = f"LAMMPS integrates rotation with nve/sphere, velocity Verlet, not {style}"
        raise SceneError("integrator.name", name, reason)
    return "nve/sphere disc" if inertia == "disc" else "nve/sphere"


def sinks(sim: Exportable, mappings: LammpsMappings) -> list[Evaporate]:
    """What each of the scene's sources says it is: a deletion of fallen particles."""
    tables = sim.scene.table("sources")
    return [
        mappings.part(source, f"sources.{name}", f"sources.{name}", tables[name], Evaporate)
        for name, source in zip(tables, sim.sources, strict=False)
    ]
