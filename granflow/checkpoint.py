"""Checkpoints: everything a run needs to continue bit for bit, as one npz blob.

A checkpoint holds the particle state (every column, parked particles included), the contact
lists in their exact order with their history, the line walls present, the step, the RNG
state, the counters of sources, sinks and the integrator, and the scene itself. Restoring
rebuilds nothing that would change the order of floating-point sums, so a resumed run
matches an uninterrupted one exactly.
"""

from __future__ import annotations

import io
import json
from typing import TYPE_CHECKING, Any

import numpy as np

from .inputs import npz_arrays

if TYPE_CHECKING:
    from .contacts import ContactBatch
    from .simulation import Simulation

FORMAT = "granflow-checkpoint-2"  # 2: each owner's part under its name; the event log digest


def capture(sim: Simulation) -> bytes:
    """Serialise ``sim`` after its last completed step, asking each owner for its state."""
    run_meta, run_arrays = sim.checkpoint_state()
    neighbours_meta, neighbours_arrays = sim.neighbours.checkpoint_state()
    groups = _groups(sim)
    arrays = (
        _prefixed("state.", sim.state.to_arrays())
        | _prefixed("run.", run_arrays)
        | _prefixed("neighbours.", neighbours_arrays)
    )
    for name, group in groups.items():
        arrays |= _prefixed(f"group.{name}.", group.list_arrays())
    meta: dict[str, Any] = {
        "format": FORMAT,
        "scene": sim.scene.data,
        "run": run_meta,
        "neighbours": neighbours_meta,
        "groups": list(groups),
        "integrator": sim.integrator.checkpoint_state(),
        "sources": [source.checkpoint_state() for source in sim.sources],
    }
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def read(blob: bytes) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(meta, arrays) of a checkpoint blob; raises ValueError if it is not one."""
    try:
        arrays = npz_arrays(io.BytesIO(blob))
        meta = json.loads(arrays.pop("meta").tobytes())
    except (ValueError, KeyError) as exc:
        raise ValueError(f"not a granflow checkpoint: {exc}") from exc
    if meta.get("format") != FORMAT:
        raise ValueError(f"not a granflow checkpoint (format {meta.get('format')!r})")
    return meta, arrays


def restore(sim: Simulation, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Put a freshly built ``sim`` (same scene) into the checkpointed state: each owner
    restores its own part, the contact lists after the line walls they index."""
    sim.state.restore_arrays(_unprefixed("state.", arrays))
    sim.restore_state(meta["run"], _unprefixed("run.", arrays))
    groups = _groups(sim)
    for name in meta["groups"]:
        groups[name].restore_list(sim.state, _unprefixed(f"group.{name}.", arrays))
    sim.neighbours.restore_state(meta["neighbours"], _unprefixed("neighbours.", arrays))
    sim.integrator.restore_state(meta["integrator"])
    for source, saved in zip(sim.sources, meta["sources"], strict=True):
        source.restore_state(saved)


def _groups(sim: Simulation) -> dict[str, ContactBatch]:
    return {"pairs": sim.pairs} | ({"lines": sim.lines} if sim.lines is not None else {})


def _prefixed(prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {f"{prefix}{key}": value for key, value in arrays.items()}


def _unprefixed(prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
