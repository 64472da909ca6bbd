"""Files read back: there, a file, and what they claim to be. An .npz is read as arrays only,
never unpickled, so a damaged file or one holding objects is refused, not executed; each
failure is one ``SceneError`` naming the file."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import IO

import numpy as np

from .errors import SceneError

NPZ_MAGIC = b"PK\x03\x04"  # an .npz is a zip archive of .npy files


def existing_file(path: Path, field: str) -> Path:
    """``path`` if it is a file to read: nothing there, a folder or anything else is a
    ``SceneError`` of ``field`` saying which."""
    path = Path(path)
    if path.is_dir():
        raise SceneError(field, str(path), "is a directory, not a file")
    if not path.exists():
        raise SceneError(field, str(path), "no such file")
    if not path.is_file():
        raise SceneError(field, str(path), "is not a regular file")
    return path


def npz_arrays(source: Path | IO[bytes]) -> dict[str, np.ndarray]:
    """Every array of the .npz ``source`` (a path or a binary file), read at once; a
    ValueError saying what is wrong where it is not a whole .npz of plain arrays."""
    with contextlib.ExitStack() as stack:
        handle = stack.enter_context(open(source, "rb")) if isinstance(source, Path) else source
        if handle.read(len(NPZ_MAGIC)) != NPZ_MAGIC:
            raise ValueError("not an .npz file (empty, or something else)")
        handle.seek(0)
        try:
            with np.load(handle, allow_pickle=False) as data:
                return {name: data[name] for name in data.files}
        except Exception as exc:  # noqa: BLE001 - whatever a damaged archive raises
            if isinstance(exc, ValueError) and "allow_pickle" in str(exc):
                why = "holds an object array (a pickle), which granflow never loads"
            else:
                why = f"damaged or truncated ({type(exc).__name__}: {exc})"
            raise ValueError(why) from exc


def read_npz(path: Path, field: str) -> dict[str, np.ndarray]:
    """Every array of the .npz file ``path``; a ``SceneError`` of ``field`` naming the file
    where it is missing, a folder, damaged, truncated or holds objects."""
    existing_file(path, field)
    try:
        return npz_arrays(path)
    except ValueError as exc:
        raise SceneError(field, str(path), str(exc)) from None
