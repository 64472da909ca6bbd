"""The .rrd file of a Rerun recording, written here rather than by Rerun.

Rerun's file sink writes into a pipe, and a thread copies what comes out of it into the
file. Rerun never meets the disk: a write the system refuses (a full disk) is an ``OSError``
naming the file, raised by ``check`` and ``close``, and the pipe is still emptied, so that
the recording stream's flush and disconnect always finish. (A Rerun file sink that meets a
full disk itself can leave its stream's disconnect waiting forever.) Where the system has
no named pipes, Rerun writes the file itself.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import threading
from pathlib import Path

_BLOCK = 1 << 16


class RrdFile:
    """Where a recording stream's file sink should write (``sink``) to fill ``path``."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.sink = str(self.path)
        self._refused: tuple[int, str] | None = None
        self._thread: threading.Thread | None = None
        if not hasattr(os, "mkfifo"):
            return
        self._folder = Path(tempfile.mkdtemp(prefix="granflow-rrd-"))
        try:
            self._out = open(self.path, "wb", buffering=0)  # noqa: SIM115 - closed by close()
        except BaseException:
            shutil.rmtree(self._folder, ignore_errors=True)
            raise
        self.sink = str(self._folder / "stream")
        os.mkfifo(self.sink)
        self._read = os.open(self.sink, os.O_RDONLY | os.O_NONBLOCK)
        # Held open until close(), so that the stream does not end before Rerun opens it.
        self._hold: int | None = os.open(self.sink, os.O_WRONLY | os.O_NONBLOCK)
        os.set_blocking(self._read, True)
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._copy, name="granflow-rrd", daemon=True)
        self._thread.start()

    def _copy(self) -> None:
        """Copy the stream into the file until every writer has closed the pipe; after a
        refused write, go on emptying it."""
        while data := os.read(self._read, _BLOCK):
            with self._lock:
                if self._refused is None and not self._out.closed:
                    self._write(data)
        os.close(self._read)

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        try:
            while len(view):
                view = view[self._out.write(view) :]
        except OSError as exc:
            self._refused = (exc.errno or 0, exc.strerror or str(exc))

    def check(self) -> None:
        """Raise the error of a write the system refused, naming the file."""
        if self._refused is not None:
            raise OSError(*self._refused, str(self.path))

    def close(self, timeout_s: float) -> None:
        """After the stream has let go of its sink (``disconnect``): wait at most
        ``timeout_s`` for the rest to reach the file, close it, and raise a refused write."""
        if self._thread is None:
            return
        if self._hold is not None:
            os.close(self._hold)
            self._hold = None
        self._thread.join(timeout_s)
        with self._lock:
            if self._thread.is_alive() and self._refused is None:
                self._refused = (0, f"the recording did not end within {timeout_s} s")
            self._out.close()
        shutil.rmtree(self._folder, ignore_errors=True)
        self.check()
