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

from . import events

if TYPE_CHECKING:
    from .simulation import Simulation

FORMAT = "granflow-checkpoint-2"  # 2: the insertion and discharge log digest


def capture(sim: Simulation) -> bytes:
    """Serialise ``sim`` after its last completed step."""
    arrays: dict[str, np.ndarray] = {}
    for key, value in sim.state.to_arrays().items():
        arrays[f"state.{key}"] = value
    arrays["sim.ref"] = sim._ref
    for tag, (a, b, f) in sim._line_segments.items():
        arrays[f"lines.{tag}.a"], arrays[f"lines.{tag}.b"], arrays[f"lines.{tag}.f"] = a, b, f
    groups = {"pairs": sim.pairs} | ({"lines": sim.lines} if sim.lines is not None else {})
    for name, group in groups.items():
        for key, value in group.list_arrays().items():
            arrays[f"group.{name}.{key}"] = value
    meta: dict[str, Any] = {
        "format": FORMAT,
        "scene": sim.scene.data,
        "step": sim.step,
        "dirty": sim._dirty,
        "max_overlap": sim.max_overlap,
        "window_overlap": sim._window_overlap,
        "rebuilds": sim.rebuilds,
        "event_counts": dict(sim.event_counts),
        "next_event_id": sim._next_event_id,
        "log_digest": sim.log_digest,
        "line_tags": list(sim._line_segments),
        "groups": list(groups),
        "rng": sim.rng.bit_generator.state,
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
        with np.load(io.BytesIO(blob)) as npz:
            arrays = {key: npz[key] for key in npz.files}
        meta = json.loads(arrays.pop("meta").tobytes())
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f"not a granflow checkpoint: {exc}") from exc
    if meta.get("format") != FORMAT:
        raise ValueError(f"not a granflow checkpoint (format {meta.get('format')!r})")
    return meta, arrays


def restore(sim: Simulation, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Put a freshly built ``sim`` (same scene) into the checkpointed state."""
    sim.state.restore_arrays(
        {k[len("state.") :]: v for k, v in arrays.items() if k.startswith("state.")}
    )
    sim._line_segments = {
        tag: (arrays[f"lines.{tag}.a"], arrays[f"lines.{tag}.b"], arrays[f"lines.{tag}.f"])
        for tag in meta["line_tags"]
    }
    sim._sync_lines()
    for name in meta["groups"]:
        group = sim.pairs if name == "pairs" else sim.lines
        prefix = f"group.{name}."
        group.restore_list(
            sim.state, {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
        )
    sim._ref = arrays["sim.ref"].copy()
    sim.step = int(meta["step"])
    sim._dirty = bool(meta["dirty"])
    sim.max_overlap = float(meta["max_overlap"])
    sim._window_overlap = float(meta["window_overlap"])
    sim.rebuilds = int(meta["rebuilds"])
    lifecycle = (events.RUN_STARTED, events.RUN_ENDED)  # counted afresh by each run segment
    sim.event_counts.update({k: v for k, v in meta["event_counts"].items() if k not in lifecycle})
    sim._next_event_id = int(meta["next_event_id"])
    sim.log_digest = str(meta["log_digest"])
    sim.rng.bit_generator.state = meta["rng"]
    sim.integrator.restore_state(meta["integrator"])
    for source, saved in zip(sim.sources, meta["sources"], strict=True):
        source.restore_state(saved)
    sim._resumed = True
