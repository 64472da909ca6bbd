"""One run of a study, as a worker does it: from plain data to files in ``runs/KEY/``.

The run itself is the run driver's (``granflow.driver``), as for ``granflow run``:
``summary.json`` (or ``error.json`` for a run that failed) is written atomically once the
run is over, so its presence means the run is done; ``analysis.json`` follows when asked.
A run that raises becomes ``error.json`` with its one-line message, never a crash.
"""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path
from typing import Any

from ..driver import SUMMARY
from ..io import write_json
from ..lock import folder_lock

ERROR, ANALYSIS = "error.json", "analysis.json"
ARRAYS = "analysis.npz"


def run_dir(root: str | Path, key: str) -> Path:
    """The folder of run ``key`` in the study folder ``root``."""
    return Path(root) / "runs" / key


def is_done(folder: Path, analyze: bool) -> bool:
    """True when nothing is left to do for this run."""
    if (folder / ERROR).is_file():
        return True
    return (folder / SUMMARY).is_file() and (not analyze or (folder / ANALYSIS).is_file())


def one_line(exc: BaseException) -> str:
    """An exception as one line: its type and its first line of text."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def _simulate(task: dict[str, Any], folder: Path, t0: float) -> None:
    """Run ``task`` into ``folder`` (held), its summary with the particles left at its
    ``remaining_at`` steps, every warning of the run (each once) and the task's time."""
    from .. import driver
    from ..scene import Scene

    def launch() -> driver.Launch:
        return driver.fresh(Scene(task["scene"]), folder, steps=task["steps"])

    with warnings.catch_warnings(record=True) as caught:  # what the run warns of as it goes
        warnings.simplefilter("always")
        with driver.prepared(launch, force=True, lock=False) as run:
            run.go(count_at=task["remaining_at"], extra=lambda: _notes(run.warnings, caught, t0))


def _notes(before: list[str], during: list[Any], t0: float) -> dict[str, Any]:
    """What a study's ``summary.json`` adds: the run's warnings, before it started and as
    it went, each once, and the task's time so far."""
    said = "; ".join(dict.fromkeys([*before, *(str(w.message) for w in during)]))
    return {**({"warnings": said} if said else {}), "task_time_s": time.perf_counter() - t0}


def _analyze(folder: Path) -> None:
    """``analysis.npz`` (the arrays: spectra, density, snapshots) and then
    ``analysis.json`` with the figures, so that a present ``analysis.json`` means both."""
    from ..analysis.report import analyze, write
    from ..io import atomic_write, save_npz
    from ..record.reader import read_record

    analysis = analyze(read_record(folder / "run.mcap"))
    atomic_write(folder / ARRAYS, lambda handle: save_npz(handle, analysis.arrays))
    write(analysis, folder)


def execute(task: dict[str, Any], root: str) -> dict[str, Any]:
    """Do what is missing of run ``task`` under ``root`` and return its files' contents.
    The run's folder is held while it is worked on; one that another process holds (a
    second sweep of the same study, a worker thought lost) is waited for, and what that
    process finished is not done again."""
    folder = run_dir(root, task["key"])
    with folder_lock(folder, "run", wait=True):
        return _complete(task, folder)


def _complete(task: dict[str, Any], folder: Path) -> dict[str, Any]:
    """Run, then analyse, what ``folder`` (held) still lacks; return its files' contents."""
    t0 = time.perf_counter()
    if not (folder / SUMMARY).is_file() and not (folder / ERROR).is_file():
        try:
            _simulate(task, folder, t0)
        except Exception as exc:  # noqa: BLE001 - every failure of a run becomes a row
            error = {"error": one_line(exc), "task_time_s": time.perf_counter() - t0}
            write_json(folder / ERROR, error)
    if task["analyze"] and (folder / SUMMARY).is_file() and not (folder / ANALYSIS).is_file():
        try:
            _analyze(folder)
        except Exception as exc:  # noqa: BLE001 - a failed analysis is a failed row
            write_json(folder / ERROR, {"error": f"analysis: {one_line(exc)}"})
    return read_run(folder)


def read_run(folder: Path) -> dict[str, Any]:
    """The contents of a run's result files: ``summary``, ``analysis``, ``error``."""
    out: dict[str, Any] = {}
    for name, path in (("summary", SUMMARY), ("analysis", ANALYSIS), ("error", ERROR)):
        if (folder / path).is_file():
            out[name] = json.loads((folder / path).read_text("utf-8"))
    return out
