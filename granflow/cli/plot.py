"""``granflow plot DIR [DIR ...]``: a run's snapshots side by side, each panel with the mean
count of the other runs' and its seed standard error where they are given."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..extras import require


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The run to draw, and the runs of its ensemble."""
    parser.add_argument("run_dir", type=Path, metavar="DIR")
    parser.add_argument("ensemble", type=Path, nargs="*", metavar="DIR", help="more runs")


def handle(args: argparse.Namespace) -> int:
    """Write ``DIR/snapshots.png``."""
    require("plot", "plot")
    from ..plotting.snapshots import snapshot_figure

    runs = [args.run_dir, *args.ensemble] if args.ensemble else []
    path = snapshot_figure(args.run_dir, ensemble=runs)
    print(f"wrote {path}")
    return 0
