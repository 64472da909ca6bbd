"""Checkpoints: everything a run needs to continue bit for bit, as one npz blob.

A checkpoint holds the particle state (every column, parked particles included) and the
generator's state, the contact lists in their exact order with their history, the line walls
present, the neighbour list's reference, the step, the events' counters and digest, what the
stability checks have seen, the integrator's and the plugins' states, and the scene itself.
Each part is what its owner hands over (``checkpoint_state``, ``to_arrays``, ``list_arrays``)
under the owner's name; this module composes them and hands each back to its owner.
Restoring rebuilds nothing that would change the order of floating-point sums, so a resumed
run matches an uninterrupted one exactly.
"""

from __future__ import annotations

import io
import json
from typing import Any

import numpy as np

from .engine import Engine
from .inputs import npz_arrays
from .io import save_npz
from .plugins import PluginManager
from .run import Run
from .scene import Scene
from .system import System

FORMAT = "granflow-checkpoint-3"  # 3: the system apart (no placement on resume), plugins by name


def capture(scene: Scene, system: System, engine: Engine, run: Run) -> bytes:
    """Serialise a run after its last completed step, asking each owner for its part."""
    system_meta, state_arrays = system.checkpoint_state()
    engine_meta, engine_arrays = engine.checkpoint_state()
    neighbours_meta, neighbours_arrays = engine.neighbours.checkpoint_state()
    plugins_meta, plugins_arrays = run.operations.checkpoint_state()
    groups = engine.groups_by_name()
    arrays = (
        _prefixed("state.", state_arrays)
        | _prefixed("engine.", engine_arrays)
        | _prefixed("neighbours.", neighbours_arrays)
        | _prefixed("plugins.", plugins_arrays)
    )
    for name, group in groups.items():
        arrays |= _prefixed(f"group.{name}.", group.list_arrays())
    meta: dict[str, Any] = {
        "format": FORMAT,
        "scene": scene.data,
        "system": system_meta,
        "engine": engine_meta,
        "neighbours": neighbours_meta,
        "groups": list(groups),
        "integrator": engine.integrator.checkpoint_state(),
        "run": run.checkpoint_state(),
        "events": run.events.checkpoint_state(),
        "checks": run.checks.checkpoint_state(),
        "plugins": plugins_meta,
    }
    return pack(meta, arrays)


def pack(meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> bytes:
    """The blob of (meta, arrays), which ``read`` takes apart again."""
    buffer = io.BytesIO()
    packed = arrays | {"meta": np.frombuffer(json.dumps(meta).encode(), np.uint8)}
    save_npz(buffer, packed, compress=False)
    return buffer.getvalue()


def read(blob: bytes) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(meta, arrays) of a checkpoint blob; raises ValueError if it is not one."""
    try:
        arrays = npz_arrays(io.BytesIO(blob))
        meta = json.loads(arrays.pop("meta").tobytes())
    except (ValueError, KeyError) as exc:
        raise ValueError(f"not a granflow checkpoint: {exc}") from exc
    if meta.get("format") != FORMAT:
        raise ValueError(
            f"not a granflow checkpoint of this version (format {meta.get('format')!r}; "
            f"this granflow reads {FORMAT!r})"
        )
    return meta, arrays


def restore_system(
    scene: Scene, plugins: PluginManager, meta: dict[str, Any], arrays: dict[str, np.ndarray]
) -> System:
    """The checkpoint's system, for a run of ``scene``: walls drawn again, particles as
    saved, nothing placed."""
    return System.restore(scene, plugins, meta["system"], _unprefixed("state.", arrays))


def restore(engine: Engine, run: Run, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Put a freshly made engine and run (on the restored system) into the checkpointed
    state: each owner restores its own part, the contact lists after the line walls they
    index."""
    engine.restore_state(meta["engine"], _unprefixed("engine.", arrays))
    groups = engine.groups_by_name()
    for name in meta["groups"]:
        groups[name].restore_list(engine.state, _unprefixed(f"group.{name}.", arrays))
    engine.neighbours.restore_state(meta["neighbours"], _unprefixed("neighbours.", arrays))
    engine.integrator.restore_state(meta["integrator"])
    run.restore_state(meta["run"])
    run.events.restore_state(meta["events"])
    run.checks.restore_state(meta["checks"])
    run.operations.restore_state(meta["plugins"], _unprefixed("plugins.", arrays))


def _prefixed(prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {f"{prefix}{key}": value for key, value in arrays.items()}


def _unprefixed(prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
