"""One run from its start to ``summary.json``, as ``granflow run``, ``granflow run --resume``
and a study's worker all do it.

``fresh`` (a scene) or ``resumed`` (a record's newest intact checkpoint) builds a ``Launch``;
``prepared`` builds it, holds its output folder (``lock``), looks for an earlier run's files
there and makes the pre-flight check, keeping what building and the check warned of; the
``Prepared`` run it yields is started by ``go``, which writes ``summary.json`` atomically::

    with prepared(lambda: fresh(scene, folder)) as run:
        for message in run.warnings: ...
        summary = run.go()

What the recorders need from outside the scene reaches them through their declared type
(``granflow.Recorder``): ``resumed`` tells each which run it continues, and
``Prepared.recorders(LiveRecorder)`` finds those that can stream to a viewer.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from . import checkpoint
from .errors import SceneError
from .inputs import existing_file
from .interfaces import Observer
from .io import write_json
from .lock import folder_lock
from .outputs import remove, stale_run_files
from .plugins import default_manager
from .record.recorder import Recorder
from .scene import Scene
from .scene_text import apply_override, parse_override, remove_key
from .simulation import Simulation

SUMMARY = "summary.json"
R = TypeVar("R", bound=Recorder)


@dataclass(frozen=True)
class Launch:
    """A run built: its simulation, the folder it writes and the steps it is to go."""

    simulation: Simulation
    folder: Path
    steps: int


def with_recorders(scene: Scene) -> Scene:
    """The scene with an observer table (defaults) for every recorder that the plugins
    provide and that can be imported, where the scene has none; a warning for each plugin
    that could not be loaded."""
    manager = default_manager()
    recorders = manager.registry("recorder").loadable()
    for entry, error in manager.broken.items():
        warnings.warn(f"plugin {entry}: {error}", RuntimeWarning, stacklevel=2)
    absent = [name for name in recorders if name not in scene.table("observers")]
    return scene.with_overrides(**{f"observers.{name}": {} for name in absent}) if absent else scene


def fresh(
    scene: Scene,
    folder: Path,
    steps: int | None = None,
    record: bool = False,
    placing: Callable[[int, int], None] | None = None,
) -> Launch:
    """A new run of ``scene`` into ``folder`` for ``steps`` (default the scene's), with every
    installed recorder when ``record``; ``placing`` hears how the placement goes."""
    if record:
        scene = with_recorders(scene)
    sim = Simulation(scene, output_dir=folder, placing=placing)
    return Launch(sim, Path(folder), scene.steps if steps is None else int(steps))


def resumed(
    record_path: Path,
    folder: Path | None = None,
    overrides: Sequence[str] = (),
    unset: Sequence[str] = (),
    steps: int | None = None,
    scene: str | None = None,
) -> Launch:
    """A run continuing the record at ``record_path`` from its newest intact checkpoint (a
    warning says what a damaged record lost) into ``folder`` (default: the record's folder
    name + ``-resumed``), for ``steps`` (default: to the scene's end). ``overrides`` and
    ``unset`` may change the observers only; ``scene``, where given, must be the record's.
    Every recorder is told which run this one continues."""
    from .record.reader import read_record

    record_path = existing_file(record_path, "--resume")
    if folder is None:  # beside the record's folder: runs/fig1 -> runs/fig1-resumed
        folder = record_path.parent.with_name(record_path.parent.name + "-resumed")
    if Path(folder).resolve() == record_path.parent.resolve():
        raise SceneError("--out", str(folder), "is the folder of the record being resumed")
    try:
        record = read_record(record_path)
        blob = record.last_checkpoint()
    except (ValueError, LookupError) as exc:
        raise SceneError("--resume", str(record_path), str(exc)) from None
    recorded = Scene(record.info.scene)
    if scene is not None and scene != recorded.name:
        raise SceneError(scene, str(record_path), f"the record is a run of scene {recorded.name!r}")
    if steps is not None and steps <= 0:
        raise SceneError("--steps", steps, "must be >= 1")
    changed = None
    if overrides or unset or steps is not None:
        data = recorded.to_dict()
        for assignment in overrides:
            apply_override(data, *parse_override(assignment))
        for key in unset:
            remove_key(data, key)
        if steps is not None:  # the resumed run's scene ends where it will end
            data["scene"]["steps"] = checkpoint.read(blob)[0]["run"]["step"] + steps
        changed = Scene(data)
    sim = Simulation.from_checkpoint(blob, output_dir=folder, scene=changed)
    if record.recovery.damaged:
        warnings.warn(
            f"{record_path} is {record.recovery.describe()}; resuming from step {sim.step}, "
            "the newest intact checkpoint",
            stacklevel=2,
        )
    steps = steps if steps is not None else sim.scene.steps - sim.step
    if steps <= 0:
        raise SceneError(
            "--steps", steps, f"the record is already at step {sim.step}; give --steps"
        )
    for recorder in _recorders(sim, Recorder):
        recorder.continues(record.info.run_id)
    return Launch(sim, Path(folder), steps)


def _recorders(sim: Simulation, kind: type[R]) -> list[R]:
    return [observer for observer in sim.observers if isinstance(observer, kind)]


@dataclass
class Prepared:
    """A run built and checked whose folder is held: what building and the pre-flight check
    warned of (each message once, in order), and ``go`` to run it."""

    simulation: Simulation
    folder: Path
    steps: int
    warnings: list[str]
    _stale: list[Path] = field(repr=False)

    def recorders(self, kind: type[R]) -> list[R]:
        """The run's recorders of type ``kind`` (``Recorder``: every one)."""
        return _recorders(self.simulation, kind)

    def go(
        self,
        observers: Sequence[Observer] = (),
        count_at: Sequence[int] = (),
        extra: Callable[[], dict[str, Any]] | None = None,
    ) -> dict[str, Any]:
        """Remove an earlier run's files, run the steps with ``observers`` watching too,
        finish, and write ``summary.json``: the run's summary, the particles left at each
        step of ``count_at`` (``particles_remaining_at_STEP``) and what ``extra`` returns
        once the run is over. Returns what the file holds."""
        remove(self._stale)  # the run is about to start: nothing of the old one stays
        self._stale = []
        sim = self.simulation
        sim.observers.extend(observers)
        sim.start()
        end = sim.step + self.steps
        left: dict[str, int] = {}
        for step in sorted(set(count_at)):
            sim.run(step - sim.step)
            left[f"particles_remaining_at_{step}"] = sim.state.n_alive
        sim.run(end - sim.step)
        summary = {**sim.finish(), **left, **(extra() if extra is not None else {})}
        write_json(self.folder / SUMMARY, summary)
        return summary


@contextlib.contextmanager
def prepared(
    build: Callable[[], Launch], force: bool = False, lock: bool = True
) -> Iterator[Prepared]:
    """The run ``build`` makes, its folder held (``lock``; False where the caller holds it
    already) while the block runs. An earlier run's files in the folder are refused unless
    ``force`` (then ``go`` removes them); the pre-flight check refuses what it must. Nothing
    but the lock is written before the block, and a refused run leaves nothing behind."""
    with contextlib.ExitStack() as held:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            launch = build()
            if lock:  # before anything in the folder is looked at or removed
                held.enter_context(folder_lock(launch.folder))
            stale = stale_run_files(launch.folder, force)
            launch.simulation.check_preflight()
        messages = list(dict.fromkeys(str(w.message) for w in caught))
        yield Prepared(launch.simulation, launch.folder, launch.steps, messages, stale)
