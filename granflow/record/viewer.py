"""Start a Rerun viewer for a recording or a live stream: the desktop viewer where there is a
display, else the web viewer served on 127.0.0.1. The viewer runs in its own process, so
closing it (or never opening the web page) leaves a run alone. A finished recording reaches
the viewer as a live run does: streamed once into its gRPC server, which then idles."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from ..errors import GranflowError

HOST = "127.0.0.1"
MODES = ("desktop", "web")
START_TIMEOUT_S = 30.0
# How long a finished recording may take to reach the viewer's server.
SEND_TIMEOUT_S = 120.0
# Data the viewer's server keeps for a browser that connects late (the oldest goes first).
SERVER_MEMORY_LIMIT = "25%"


class ViewerError(GranflowError):
    """A viewer that cannot start (exit code 2)."""

    exit_code = 2


@dataclass
class Viewer:
    """A running viewer process: where a recording streams to and what a browser opens."""

    process: subprocess.Popen[bytes]
    grpc_url: str
    web_url: str | None = None

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop the viewer process (and its process group) by its id."""
        if self.process.poll() is not None:
            return
        os.killpg(self.process.pid, signal.SIGTERM)
        try:
            self.process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()


def has_display() -> bool:
    """Whether a desktop viewer could open a window here ($DISPLAY or $WAYLAND_DISPLAY)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def default_mode() -> str:
    """ "desktop" where there is a display, else "web"."""
    return "desktop" if has_display() else "web"


def rerun_binary() -> str:
    """The Rerun viewer binary of the installed rerun-sdk (``RERUN_CLI_PATH`` overrides)."""
    if "RERUN_CLI_PATH" in os.environ:
        return os.environ["RERUN_CLI_PATH"]
    import rerun_cli

    return str(Path(rerun_cli.__file__).parent / "rerun")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free now."""
    with socket.socket() as sock:
        sock.bind((HOST, 0))
        return int(sock.getsockname()[1])


def _listening(port: int) -> bool:
    with socket.socket() as sock:
        sock.settimeout(0.5)
        return sock.connect_ex((HOST, port)) == 0


def _start(args: list[str], ports: list[int], what: str) -> subprocess.Popen[bytes]:
    """Start the viewer binary with ``args``; return once it listens on all ``ports``."""
    with tempfile.TemporaryFile() as log:  # its messages, read should it fail to start
        process = subprocess.Popen(
            [rerun_binary(), *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=log,
            start_new_session=True,
        )
        deadline = time.monotonic() + START_TIMEOUT_S
        while not all(_listening(port) for port in ports):
            if process.poll() is not None:
                log.seek(0)
                lines = log.read().decode(errors="replace").splitlines()
                last = [line.strip() for line in lines if line.strip()][-1:] or ["no output"]
                raise ViewerError(f"the {what} did not start: {last[0]}")
            if time.monotonic() > deadline:
                Viewer(process, "").stop()
                raise ViewerError(f"the {what} did not listen within {START_TIMEOUT_S:.0f} s")
            time.sleep(0.1)
    return process


def recording_of(source: Path) -> tuple[str, str]:
    """The application and recording ids of the .rrd ``source``; a ``ViewerError`` naming
    it where it is no Rerun recording."""
    import rerun as rr

    try:
        with warnings.catch_warnings():  # a truncated file (a killed run) reads as far as it goes
            warnings.simplefilter("ignore")
            entries = rr.chunk.RrdReader(source).recordings()
    except (OSError, RuntimeError, ValueError) as exc:
        raise ViewerError(f"{source}: not a Rerun recording ({exc})") from None
    if not entries:
        raise ViewerError(f"{source}: holds no recording")
    return entries[0].application_id, entries[0].recording_id


def send_recording(source: Path, grpc_url: str, timeout_s: float = SEND_TIMEOUT_S) -> None:
    """Stream the .rrd ``source`` (its recording and blueprint, ids as in the file) once
    into the viewer's server at ``grpc_url``, which keeps it for browsers that come later."""
    import rerun as rr

    application_id, recording_id = recording_of(source)
    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    rec.connect_grpc(grpc_url)
    try:
        rec.log_file_from_path(source)
        rec.flush(timeout_sec=timeout_s)  # waits for the file's importer, then for the server
    except Exception as exc:  # noqa: BLE001 - whatever the SDK raises, one line
        raise ViewerError(f"{source} did not reach the viewer: {exc}") from None
    finally:
        rec.disconnect()


def _serving(viewer: Viewer, source: Path | None) -> Viewer:
    """``viewer``, once ``source`` (if any) is in it; stopped if it cannot be sent."""
    if source is not None:
        try:
            send_recording(source, viewer.grpc_url)
        except BaseException:
            viewer.stop()
            raise
    return viewer


def start_web(source: Path | None = None) -> Viewer:
    """Serve the web viewer and a gRPC server on 127.0.0.1, holding ``source`` (an .rrd)
    or waiting for a stream; the web page's URL is ``web_url``."""
    if source is not None:
        recording_of(source)  # refused before any process starts
    grpc_port, web_port = free_port(), free_port()
    args = ["--serve-web", "--bind", HOST, "--port", str(grpc_port)]
    args += ["--web-viewer-port", str(web_port), "--server-memory-limit", SERVER_MEMORY_LIMIT]
    process = _start(args, [grpc_port, web_port], "web viewer")
    grpc_url = f"rerun+http://{HOST}:{grpc_port}/proxy"
    web_url = f"http://{HOST}:{web_port}/?url={quote(grpc_url, safe='')}"
    return _serving(Viewer(process, grpc_url, web_url), source)


def start_desktop(source: Path | None = None) -> Viewer:
    """Open the desktop viewer on ``source`` (an .rrd) or waiting for a stream; a
    ``ViewerError`` where there is no display."""
    if not has_display():
        raise ViewerError(
            "no display ($DISPLAY and $WAYLAND_DISPLAY are unset) for the desktop viewer; "
            "use --web to watch in a browser"
        )
    if source is not None:
        recording_of(source)
    port = free_port()
    process = _start(["--bind", HOST, "--port", str(port)], [port], "desktop viewer")
    return _serving(Viewer(process, f"rerun+http://{HOST}:{port}/proxy"), source)


def start(mode: str, source: Path | None = None) -> Viewer:
    """``start_web`` or ``start_desktop``, by ``mode`` ("web" or "desktop")."""
    if mode not in MODES:
        raise ViewerError(f"the viewer must be one of {MODES}, not {mode!r}")
    return start_web(source) if mode == "web" else start_desktop(source)
