"""The ``granflow`` command: run, resume, record, view and analyse scenes.

Exit codes: 0 success, 2 bad input (nothing written), 3 unstable run (``exits``).

Each command is a module of this package with ``add_arguments(parser)`` and
``handle(args)``, named in ``COMMANDS`` and imported only when that command runs: listing
the scenes imports neither Dask nor pyarrow, matplotlib, mcap or rerun.
"""

from __future__ import annotations

import argparse
import importlib
import io
import sys
from dataclasses import dataclass
from typing import NoReturn, Protocol

from .. import __version__
from ..errors import GranflowError
from ..outputs import output_path
from .exits import reported


class CommandModule(Protocol):
    """What a command's module provides: its options, and the command itself (an exit code)."""

    def add_arguments(self, parser: argparse.ArgumentParser) -> None: ...

    def handle(self, args: argparse.Namespace) -> int: ...


@dataclass(frozen=True)
class Command:
    """A command: the module that adds its options and handles it, and its help;
    ``number_lists``: its options that take several numbers (``--dt 1e-4 2e-4``)."""

    module: str
    help: str
    description: str | None = None
    number_lists: frozenset[str] = frozenset()

    def load(self) -> CommandModule:
        """The command's module (imported now, on first use)."""
        return importlib.import_module(f"{__name__}.{self.module}")


COMMANDS = {
    "run": Command("run", "run a scene and write DIR/summary.json"),
    "scenes": Command("scenes", "list the built-in scenes"),
    "plugins": Command("plugins", "list the installed plugins by kind, or one plugin's parameters"),
    "plot": Command(
        "plot",
        "draw DIR/snapshots.npz as DIR/snapshots.png; with more run folders of the same "
        "scene, each panel also gives their mean count and its seed standard error",
    ),
    "analyze": Command("analyze", "the paper's measurements from a run.mcap alone"),
    "rerun": Command("rerun", "convert a run.mcap into a Rerun recording"),
    "view": Command("view", "open a run (folder, .rrd or .mcap) in the Rerun viewer"),
    "reproduce": Command(
        "reproduce",
        "run the paper's scenes as seed ensembles on Dask, check its claims",
        "Every claim's ensemble runs as a study on the sweep engine: both cores by default, "
        "or a cluster with --scheduler. Finished runs under --runs are never run again, so "
        "an interrupted reproduce goes on where it stopped.",
    ),
    "export": Command("export", "write a scene for another code"),
    "sweep": Command("sweep", "a study: parameter grid x seeds, run on Dask"),
    "compare": Command(
        "compare",
        "force models x integrators x dt x dtype for speed against accuracy, on Dask",
        "Each MODEL (a named model or a TOML file with a [forces] table) is run on a "
        "two-disc collision, an elastic gas and a short hopper at every integrator, dt and "
        "dtype, each timed and measured against the model's own run at the finest dt / 16 "
        "and its closed form where one is known; the Pareto front of each case is printed.",
        number_lists=frozenset({"--dt"}),
    ),
    "tune": Command(
        "tune",
        "time a scene at a ladder of neighbour-list skins and print the fastest",
        "Runs the scene until its particles have landed, then times each skin from that same "
        "state in alternating rounds; --write FILE writes the scene with the best skin.",
    ),
}

# Options that take a number: a negative value after them is a value, not an option.
_NUMERIC_OPTIONS = {
    "--dt",
    "--steps",
    "--seed",
    "--kn-tolerance",
    "--delete-every",
    "--skins",
    "--warmup",
    "--rounds",
}


class _UsageError(GranflowError):
    """A command line argparse cannot read."""

    exit_code = 2


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit code 2, like every other."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{self.prog}: {message}")


def _join_negative_numbers(argv: list[str], lists: frozenset[str] = frozenset()) -> list[str]:
    """``--dt -1e-4`` -> ``--dt=-1e-4``: argparse would take ``-1e-4`` for an option. An
    option of ``lists`` takes every number that follows: ``--dt 1e-4 -2e-4`` ->
    ``--dt=1e-4 --dt=-2e-4`` (the option appends)."""
    out: list[str] = []
    k = 0
    while k < len(argv):
        token = argv[k]
        k += 1
        if token not in _NUMERIC_OPTIONS:
            out.append(token)
        elif k == len(argv):
            out.append(token)
        else:
            out.append(f"{token}={argv[k]}")
            k += 1
            while token in lists and k < len(argv) and _is_number(argv[k]):
                out.append(f"{token}={argv[k]}")
                k += 1
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _parser(chosen: str | None) -> argparse.ArgumentParser:
    """Every command by name and help; the options of ``chosen`` alone, from its module."""
    parser = _Parser(prog="granflow", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"granflow {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, command in COMMANDS.items():
        options = sub.add_parser(name, help=command.help, description=command.description)
        if name == chosen:
            command.load().add_arguments(options)
    return parser


def _handle(argv: list[str]) -> int:
    """Parse ``argv`` and hand it to its command."""
    chosen = next((token for token in argv if not token.startswith("-")), None)
    lists = COMMANDS[chosen].number_lists if chosen in COMMANDS else frozenset()
    argv = _join_negative_numbers(argv, lists)
    args = _parser(chosen).parse_args(argv)
    for option in ("out", "runs"):  # outputs: an empty path is refused, not taken for .
        if isinstance(getattr(args, option, None), str):
            setattr(args, option, output_path(getattr(args, option), f"--{option}"))
    return COMMANDS[args.command].load().handle(args)


def _escape_what_the_terminal_cannot_show() -> None:
    """A scene name an ASCII terminal cannot print is escaped (``\\xfc``), rather than
    raising after the run's files are written."""
    for stream in (sys.stdout, sys.stderr):
        if isinstance(stream, io.TextIOWrapper):
            stream.reconfigure(errors="backslashreplace")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    _escape_what_the_terminal_cannot_show()
    return reported(lambda: _handle(sys.argv[1:] if argv is None else argv))
