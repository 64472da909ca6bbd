"""``granflow analyze RUN.mcap``: the paper's measurements from the record alone."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..extras import require
from ..outputs import check_writable_folder
from .common import read, warn


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The record and where its analysis goes."""
    parser.add_argument("record", type=Path, metavar="RUN.mcap")
    parser.add_argument("--out", type=str, help="output folder (default: beside the record)")


def handle(args: argparse.Namespace) -> int:
    """Write ``analysis.json`` and the figures; warn where the measurement falls short."""
    require("plot", "analyze")  # its figures: refused before anything is written
    from ..analysis.report import analyze, write

    out = args.out if args.out is not None else Path(args.record).parent / "analysis"
    check_writable_folder(out)
    analysis = analyze(read(args.record))
    warning = analysis.results.get("measurement_warning")
    if warning:
        warn(warning)
    for path in write(analysis, out):
        print(f"wrote {path}")
    return 0
