"""The observer side of the record: a running simulation read into the record's plain types
(``model``), for the recorders and the memory record. The record format (``schema``,
``points``, ``writer``, ``recovery``, ``reader``) never reads the engine; this module does."""

from __future__ import annotations

import json
import time
import uuid
from typing import Any

import numpy as np

from .. import __version__
from ..energy import spin_energy
from ..scene_keys import UNITS
from .jsonable import dumps
from .model import Frame, RunInfo, Statistics


def frame_of(simulation: Any) -> Frame:
    """The particles in play now: ids, positions, velocities, diameters (and spins)."""
    s = simulation.state
    ids, pos, vel, diam = s.live()
    omega = s.omega[s.alive] if s.spinning else None  # a copy, as live()'s are
    return Frame(simulation.step, simulation.time, ids, pos, vel, diam, omega)


def statistics_of(simulation: Any) -> Statistics:
    """Particles in the hopper, discharged, kinetic energy (translational), largest overlap
    and contacts, now, and where the particles spin their rotational kinetic energy (the
    outflow rate needs the previous sample: the recorder adds it)."""
    s = simulation.state
    alive = s.alive
    speed2 = np.abs(s.vel[alive]) ** 2
    groups = simulation.engine.contact_groups
    contacts = sum(int(np.count_nonzero(g.touch)) for g in groups if g.size)
    values = {
        "particles": float(np.count_nonzero(alive)),
        "discharged": float(simulation.event_counts["discharged"]),
        "kinetic_energy": float(0.5 * np.sum(s.mass[alive] * speed2)),
        "max_overlap_ratio": simulation.engine.current_overlap() / simulation.system.mean_diameter,
        "contacts": float(contacts),
    }
    if s.spinning:
        values["rotational_energy"] = spin_energy(s, alive)
    return Statistics(simulation.step, simulation.time, values)


def line_walls_of(simulation: Any) -> np.ndarray:
    """(S, 2) complex: the line walls a simulation has now, all tags together."""
    parts = [np.column_stack((a, b)) for a, b, _ in simulation.engine.line_walls.values()]
    return np.concatenate(parts) if parts else np.empty((0, 2), np.complex128)


def line_walls_key(simulation: Any) -> tuple[tuple[str, int], ...]:
    """Which line walls a simulation has now (their tags and the identity of their arrays):
    it changes exactly when a set of line walls comes or goes."""
    return tuple((tag, id(parts[0])) for tag, parts in simulation.engine.line_walls.items())


def run_info_of(simulation: Any, run_id: str | None = None) -> RunInfo:
    """The run info of a running simulation (walls and line walls as they are now);
    ``run_id`` defaults to the scene's name and a fresh random suffix."""
    s = simulation.state
    return RunInfo(
        run_id=run_id or f"{simulation.scene.name}-{uuid.uuid4().hex[:12]}",
        version=__version__,
        units=simulation.scene.units,
        scene=simulation.scene.data,
        walls_pos=s.pos_all[: s.n_walls].copy(),
        walls_diam=s.diam_all[: s.n_walls].copy(),
        segments=line_walls_of(simulation),
    )


def run_metadata(
    simulation: Any, run_id: str, settings: dict[str, Any], parent_run_id: str | None = None
) -> dict[str, str]:
    """The ``granflow.run`` metadata of a simulation about to be recorded."""
    scene = simulation.scene
    return {
        "run_id": run_id,
        "granflow_version": __version__,
        "units": scene.units,
        "units_description": UNITS.get(scene.units, ""),
        "time_unit": "log_time = simulated time in ns; sequence = step mod 2**32",
        "scene_name": scene.name,
        "seed": str(scene.seed),
        "dt": repr(scene.dt),
        "start_step": str(simulation.step),
        "resumed": json.dumps(simulation.resumed),
        "parent_run_id": parent_run_id or "",
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "scene": dumps(scene.data),
        "recorder": dumps(settings),
    }
