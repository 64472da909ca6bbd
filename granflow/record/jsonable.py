"""JSON for the record and the results files: numpy values as Python ones, NaN as null."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np


def _default(value: Any) -> Any:
    """What ``json.dumps`` cannot write by itself: numpy arrays and scalars, paths."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def jsonable(value: Any) -> Any:
    """``value`` in plain JSON types: numpy values as Python numbers and lists, paths as
    strings, tuples as lists, and non-finite floats as None (standard JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def to_json(doc: Any) -> bytes:
    """Compact standard JSON of ``doc``; cleaned with ``jsonable`` only when it must be."""
    try:
        text = json.dumps(doc, default=_default, separators=(",", ":"), allow_nan=False)
    except ValueError:  # a non-finite float somewhere: the slower, cleaning pass
        text = json.dumps(jsonable(doc), separators=(",", ":"), allow_nan=False)
    return text.encode()


def dumps(value: Any) -> str:
    """JSON text of one value, numpy values and paths included (NaN kept as ``NaN``)."""
    return json.dumps(value, default=_default)


def flat_metadata(doc: dict[str, Any], prefix: str = "") -> dict[str, str]:
    """A nested dict as MCAP metadata: dotted keys, each value as JSON text."""
    out: dict[str, str] = {}
    for key, value in doc.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            out.update(flat_metadata(value, f"{name}."))
        else:
            out[name] = dumps(value)
    return out
