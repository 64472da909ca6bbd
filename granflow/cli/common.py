"""What several commands share: the ``--set`` option, a warning line, and a record read
back with a word on how much of it is intact."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import SceneError
from ..inputs import existing_file

if TYPE_CHECKING:
    from ..record.reader import RunRecord


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """``--set KEY=VALUE``, as often as needed."""
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene key by its dotted path",
    )


def warn(message: str) -> None:
    """One warning line on stderr."""
    print(f"granflow: warning: {message}", file=sys.stderr)


def read(path: Path) -> RunRecord:
    """The record at ``path``; one warning line says how much of it is used when it was cut
    short (a killed writer) or is damaged."""
    from ..record.reader import read_record

    existing_file(path, "record")
    try:
        record = read_record(path)
    except ValueError as exc:
        raise SceneError("record", str(path), str(exc)) from None
    if not record.recovery.intact:
        warn(f"{path} is {record.recovery.describe()}; using what is intact")
    return record
