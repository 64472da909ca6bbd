"""Atomic file writes: a result file is either complete or absent, never half-written."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np


def atomic_write(path: Path, write: Callable[[IO[bytes]], object]) -> None:
    """Call ``write`` on a temporary file beside ``path`` (what it returns is not read), then
    rename it into place."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
        move_into_place(Path(tmp), path)
    except OSError as exc:  # a full disk: the error names the file that was being written
        Path(tmp).unlink(missing_ok=True)
        if exc.filename is None:
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def move_into_place(tmp: Path, path: Path) -> None:
    """Rename a finished temporary file onto ``path`` with ordinary file permissions
    (``mkstemp`` makes it private)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)


def save_npz(handle: IO[bytes], arrays: Mapping[str, np.ndarray], compress: bool = True) -> None:
    """Write ``arrays`` to ``handle`` as an .npz archive, each under its name (compressed
    unless ``compress`` is False). numpy takes a name ``allow_pickle`` for its own keyword,
    so an array of that name is refused."""
    if "allow_pickle" in arrays:
        raise ValueError("an .npz cannot hold an array named 'allow_pickle' by name")
    save = np.savez_compressed if compress else np.savez
    save(handle, **arrays)  # type: ignore[arg-type]  # no key is allow_pickle: refused above


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON, atomically."""
    text = json.dumps(data, indent=2, sort_keys=False) + "\n"
    atomic_write(path, lambda handle: handle.write(text.encode()))
