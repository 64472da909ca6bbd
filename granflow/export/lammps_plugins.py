"""Asks each plugin of a built scene what it is in LAMMPS (its ``lammps`` method).

The exporter knows LAMMPS, not granflow's plugins: a force law, wall model, integrator or
source says how it maps (see ``lammps_model``), and what cannot say is refused in one line
naming the scene field and the plugin's class.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..errors import SceneError
from .lammps_model import Evaporate, FrozenDiscs, LammpsContact, NotExpressible, PairModel

if TYPE_CHECKING:
    from .exportable import Exportable


def class_path(plugin: object) -> str:
    """``module.Class`` of a plugin instance, to name it in a refusal."""
    cls = type(plugin)
    return f"{cls.__module__}.{cls.__qualname__}"


def ask(plugin: object, table: str, field: str, value: Any, expected: type, *args: Any) -> Any:
    """``plugin.lammps(*args)``, checked to be an ``expected``; a plugin without one is
    refused as ``field`` = ``value``, a parameter it says LAMMPS cannot express as
    ``table.param``."""
    path = class_path(plugin)
    method = getattr(plugin, "lammps", None)
    if method is None:
        raise SceneError(field, value, f"{path} has no LAMMPS equivalent: no lammps() method")
    try:
        part = method(*args)
    except NotExpressible as exc:
        raise SceneError(f"{table}.{exc.param}", exc.value, f"{path}: {exc.reason}") from None
    if part is None:
        reason = f"{path} has no LAMMPS equivalent: its lammps() returns None"
        raise SceneError(field, value, reason)
    if not isinstance(part, expected):
        raise SceneError(
            field, value, f"{path}.lammps() gave a {type(part).__name__}, not {expected.__name__}"
        )
    return part


def force_model(sim: Exportable) -> PairModel:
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
        part = ask(law, field, field, tables.get(name), LammpsContact)
        parts.append((field, class_path(law), part))
    return PairModel.compose(parts)


def wall_discs(sim: Exportable) -> FrozenDiscs | None:
    """What the scene's wall model says its discs are (None: the scene has no walls)."""
    walls = sim.walls
    if not len(walls.disc_pos) and not len(walls.seg_a):
        return None
    params = {k: v for k, v in sim.scene.table("walls").items() if k != "segments"}
    name = params.pop("model")
    model = sim.plugins.create("wall_model", name, params, "walls")
    discs = ask(model, "walls", "walls.model", name, FrozenDiscs, walls)
    if len(discs.frictional) != sim.state.n_walls:
        flags, n = len(discs.frictional), sim.state.n_walls
        reason = f"{class_path(model)}.lammps() gave {flags} friction flags for {n} discs"
        raise SceneError("walls.model", name, reason)
    return discs


def integrator_fix(sim: Exportable) -> str:
    """The style of the LAMMPS fix that integrates as the scene's integrator does."""
    name = sim.scene.table("integrator").get("name")
    return ask(sim.integrator, "integrator", "integrator.name", name, str)


def sinks(sim: Exportable) -> list[Evaporate]:
    """What each of the scene's sources says it is: a deletion of fallen particles."""
    tables = sim.scene.table("sources")
    return [
        ask(source, f"sources.{name}", f"sources.{name}", tables[name], Evaporate)
        for name, source in zip(tables, sim.sources, strict=False)
    ]
