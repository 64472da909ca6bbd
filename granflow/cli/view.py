"""``granflow view RUN``: a run folder, an .rrd or an .mcap (converted once, as ``rerun``
writes it) in the Rerun viewer, on the desktop or served on the web."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import SceneError
from ..inputs import existing_file
from .common import read


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """What to show and where."""
    parser.add_argument("run", type=Path, metavar="RUN")
    parser.add_argument(
        "--web", action="store_true", help="serve the web viewer on 127.0.0.1 and print its URL"
    )


def handle(args: argparse.Namespace) -> int:
    """Start the viewer on the recording and say where it is."""
    from ..record import viewer

    target = _recording_in(Path(args.run))
    if target.suffix == ".mcap":
        converted = target.with_name(f"{target.stem}-converted.rrd")  # as `rerun` writes it
        if converted.exists():
            existing_file(converted, "run")
        else:
            from ..record.rerun_convert import convert_record

            convert_record(read(target), converted)
        target = converted
    shown = viewer.start("web" if args.web else "desktop", target)
    if shown.web_url:
        print(f"serving {target} at {shown.web_url} (stop it with: kill {shown.process.pid})")
    else:
        print(f"opened {target} in the Rerun viewer")
    return 0


def _recording_in(target: Path) -> Path:
    """What ``view`` shows for ``target``: the file itself, or a run folder's run.rrd,
    run-converted.rrd or run.mcap, the first there; anything else is one line."""
    if not target.exists():
        raise SceneError("run", str(target), "no such file or folder")
    if not target.is_dir():
        return existing_file(target, "run")
    for name in ("run.rrd", "run-converted.rrd", "run.mcap"):
        if (target / name).exists():
            return existing_file(target / name, "run")
    why = "is a directory that holds no run.rrd or run.mcap (--no-record?)"
    raise SceneError("run", str(target), why)
