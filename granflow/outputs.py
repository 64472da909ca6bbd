"""Output folders and files that are never stale and never replaced without being asked."""

from __future__ import annotations

import shutil
from pathlib import Path, PurePath

from .errors import SceneError

# What `granflow run` and the commands after it write into a run's folder.
RUN_OUTPUTS = (
    "summary.json",
    "run.mcap",
    "run.rrd",
    "run-converted.rrd",
    "snapshots.npz",
    "snapshots.png",
    "density.npz",
    "analysis",
)


def output_path(text: str, field: str = "--out") -> Path:
    """The path a user gave for an output; an empty one is refused (it would mean the
    current folder, which nobody types on purpose)."""
    if not text.strip():
        raise SceneError(field, text, "is empty: give a folder (. for the current one)")
    return Path(text)


def default_folder(root: str, name: str, field: str) -> Path:
    """``root/name``, the folder an output goes to by default, if ``name`` keeps it
    inside ``root``: an absolute name or one with ``..`` is refused."""
    parts = PurePath(name)
    if parts.is_absolute() or ".." in parts.parts:
        raise SceneError(
            field, name, f"would put the output outside {root}/: give --out, or a plain name"
        )
    return Path(root) / parts


def check_not_a_run(path: Path, field: str = "--out") -> None:
    """Refuse a study folder that holds a run of its own (``granflow run``'s files)."""
    path = Path(path)
    ours = sorted(p.name for p in path.iterdir() if p.name in RUN_OUTPUTS) if path.is_dir() else []
    if ours:
        raise SceneError(
            field, str(path), f"holds a run ({', '.join(ours)}): a study needs a folder of its own"
        )


def check_writable_folder(path: Path, field: str = "--out") -> Path:
    """``path`` if it is, or can become, a folder: no part of it may be a regular file."""
    path = Path(path)
    for part in (path, *path.parents):
        if part.exists():
            if not part.is_dir():
                what = "is a file" if part == path else f"is under the file {part}"
                raise SceneError(field, str(path), f"cannot be a folder: it {what}")
            break
    return path


def check_new_file(path: Path, force: bool, field: str = "--out") -> Path:
    """``path`` if a file may be written there: its folder can exist and, unless
    ``force``, nothing is there yet."""
    path = Path(path)
    check_writable_folder(path.parent, field)
    if path.is_dir():
        raise SceneError(field, str(path), "is a directory, not a file")
    if path.exists() and not force:
        raise SceneError(field, str(path), "exists; give --force to replace it")
    return path


def stale_run_files(path: Path, force: bool) -> list[Path]:
    """The files of an earlier run in ``path`` that a new run there would leave stale:
    refused unless ``force``; the caller removes them (``remove``) once the new run is known
    to start. Only a run's own files count: whatever else the folder holds stays."""
    check_writable_folder(path)
    if not path.is_dir():
        return []
    ours = sorted(p for p in path.iterdir() if p.name in RUN_OUTPUTS)
    if ours and not force:
        names = ", ".join(p.name for p in ours)
        raise SceneError(
            "--out", str(path), f"holds another run ({names}); give --force to replace it"
        )
    return ours


def remove(paths: list[Path]) -> None:
    """Delete files and folders."""
    for p in paths:
        shutil.rmtree(p) if p.is_dir() else p.unlink()
