"""One run at a time in an output folder: a lock file in the folder names the process that
writes there (its PID, host and start time), so that a second run is refused rather than
mixing its files with the first's. A lock whose process has gone (a killed run) is taken over:
on this host when its PID is dead or is another process now, from another host (a shared file
system) when its holder has not refreshed it for ``LEASE_S`` seconds."""

from __future__ import annotations

import contextlib
import json
import os
import socket
import threading
import time
import uuid
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

from .errors import SceneError
from .outputs import check_writable_folder

LOCK_FILE = ".granflow.lock"
HEARTBEAT_S = 10.0  # how often a holder refreshes its lock's modification time
LEASE_S = 60.0  # a lock from another host not refreshed for this long is stale
WRITING_S = 2.0  # a lock without readable contents for this long was left half-written
POLL_S = 0.5  # between two tries of a lock that is waited for


@dataclass(frozen=True)
class Holder:
    """The process that holds a lock, and a token of the one time it took it."""

    pid: int
    host: str
    started: str  # the process's start time as the system counts it; "" where unknown
    token: str

    @classmethod
    def this_process(cls) -> Holder:
        """This process, with a fresh token."""
        return cls(os.getpid(), socket.gethostname(), _start_time(os.getpid()), uuid.uuid4().hex)

    def text(self) -> str:
        """What the lock file holds: one line of JSON."""
        return json.dumps(asdict(self)) + "\n"

    @classmethod
    def parse(cls, text: str) -> Holder | None:
        """The holder written in ``text``; None where it is not (yet) one."""
        try:
            data = json.loads(text)
            return cls(int(data["pid"]), str(data["host"]), str(data["started"]), data["token"])
        except (ValueError, TypeError, KeyError):
            return None

    def alive(self, lock: Path) -> bool:
        """Whether the process that wrote ``lock`` may still be running."""
        if self.host != socket.gethostname():  # no PID to ask: its heartbeat says
            return _age_s(lock) < LEASE_S
        try:
            os.kill(self.pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:  # someone else's process: alive
            pass
        now = _start_time(self.pid)
        return not (self.started and now and now != self.started)  # else the PID was reused


def _start_time(pid: int) -> str:
    """When process ``pid`` started, in clock ticks since boot (Linux); "" elsewhere."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return ""


def _age_s(path: Path) -> float:
    try:
        return time.time() - path.stat().st_mtime
    except FileNotFoundError:
        return 0.0


def _read(path: Path) -> str | None:
    try:
        return path.read_text()
    except FileNotFoundError:
        return None


def _set_aside(path: Path, seen: str) -> None:
    """Remove the stale lock ``path`` that held ``seen``, unless another process has just
    replaced it with its own (then that one is put back)."""
    aside = path.with_name(f"{path.name}.{os.getpid()}.stale")
    try:
        os.rename(path, aside)  # atomic: of two processes breaking one lock, one moves it
    except FileNotFoundError:
        return
    if _read(aside) != seen:
        with contextlib.suppress(FileExistsError):
            os.link(aside, path)
    aside.unlink(missing_ok=True)


def _take(path: Path, me: Holder) -> Holder | None:
    """Create the lock ``path`` for ``me``: None once it is ours, else its live holder."""
    while True:
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            seen = _read(path)
            if seen is None:  # released meanwhile
                continue
            holder = Holder.parse(seen)
            if holder is None and _age_s(path) < WRITING_S:  # its writer is writing it now
                time.sleep(0.05)
                continue
            if holder is not None and holder.alive(path):
                return holder
            _set_aside(path, seen)
            continue
        with os.fdopen(fd, "w") as handle:
            handle.write(me.text())
        return None


def _heartbeat(path: Path, stop: threading.Event) -> None:
    """Refresh ``path``'s modification time until ``stop``, so that another host sees the
    lock as held."""
    while not stop.wait(HEARTBEAT_S):
        with contextlib.suppress(OSError):
            os.utime(path)


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and those of its parents that do not exist yet, deepest first."""
    missing = []
    for part in (folder, *folder.parents):
        if part.exists():
            break
        missing.append(part)
    return missing


@contextlib.contextmanager
def folder_lock(folder: Path, field: str = "--out", wait: bool = False) -> Iterator[Path]:
    """Hold ``folder``'s lock (creating the folder) while the block runs, and release it
    however the block ends. A folder that another live run holds is refused in one line
    naming ``field``, the folder and that run's PID, or with ``wait`` waited for. Folders
    made here that are still empty at the end are removed: a refused run leaves nothing."""
    folder = check_writable_folder(Path(folder), field)
    created = _missing_folders(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path, me = folder / LOCK_FILE, Holder.this_process()
    try:
        while (holder := _take(path, me)) is not None:
            if not wait:
                raise SceneError(
                    field,
                    str(folder),
                    f"another granflow run is writing there (PID {holder.pid} on "
                    f"{holder.host}, lock {path}); wait for it to end or choose another {field}",
                )
            time.sleep(POLL_S)
        stop = threading.Event()
        beat = threading.Thread(target=_heartbeat, args=(path, stop), daemon=True)
        beat.start()
        try:
            yield path
        finally:
            stop.set()
            beat.join()
            if _read(path) == me.text():
                path.unlink()
    finally:
        for part in created:
            try:
                part.rmdir()
            except OSError:  # holds files: a run's outputs, or someone else's
                break
