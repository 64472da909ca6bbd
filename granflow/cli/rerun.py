"""``granflow rerun RUN.mcap``: the record as a Rerun recording, ``RUN-converted.rrd``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..outputs import check_new_file
from .common import read


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The record, the .rrd to write and what the colours show."""
    parser.add_argument("record", type=Path, metavar="RUN.mcap")
    parser.add_argument(
        "--out", type=str, help="the .rrd to write (default: RUN-converted.rrd beside it)"
    )
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    parser.add_argument("--color-by", choices=["speed", "density", "spin"], default="speed")


def handle(args: argparse.Namespace) -> int:
    """Convert, never replacing a file unasked."""
    from ..record.rerun_convert import convert_record

    source = Path(args.record)
    out = args.out if args.out is not None else source.with_name(f"{source.stem}-converted.rrd")
    check_new_file(out, args.force)
    record = read(source)
    print(f"wrote {convert_record(record, out, color_by=args.color_by)}")
    return 0
