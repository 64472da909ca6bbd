"""``granflow compare``: force models for speed against accuracy, on the sweep engine, with
the table, the Pareto fronts (printed) and their figure written to ``--out``."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from ..errors import SceneError
from ..extras import require


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The models, the grid, the workers and where the outputs go."""
    parser.add_argument(
        "models",
        nargs="+",
        metavar="MODEL",
        help="a named model (paper, hooke, ...) or a TOML file",
    )
    parser.add_argument("--integrators", nargs="+", metavar="NAME", help="integrators to compare")
    parser.add_argument(
        "--dt", nargs="+", action="extend", type=str, metavar="DT", help="time steps to compare"
    )
    parser.add_argument("--dtype", nargs="+", metavar="DTYPE", help="float64 and/or float32")
    parser.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    parser.add_argument("--out", type=str, help="output folder (default runs/compare)")
    parser.add_argument("--quick", action="store_true", help="small cases, few dts: a minute")
    parser.add_argument("--quiet", action="store_true", help="no progress line")


def _dts(texts: list[str] | None) -> list[float] | None:
    """The ``--dt`` values as numbers; one that is not is refused by name."""
    if texts is None:
        return None
    values = []
    for text in texts:
        try:
            values.append(float(text))
        except ValueError:
            raise SceneError("--dt", text, "not a number") from None
    return values


def handle(args: argparse.Namespace) -> int:
    """Check every input, run the comparison, write its files, print its fronts."""
    require("sweep", "compare")
    from ..compare.report import front_table
    from ..compare.run import compare, plan

    if args.workers is not None and args.workers < 1:
        raise SceneError("--workers", args.workers, "must be >= 1")
    comparison = plan(args.models, args.integrators, _dts(args.dt), args.dtype, args.quick)
    out = args.out if args.out is not None else Path("runs/compare")
    argv = ["granflow", "compare", *args.models]
    for option, values in (("--integrators", args.integrators), ("--dt", args.dt)):
        argv += [option, *values] if values else []
    argv += ["--dtype", *args.dtype] if args.dtype else []
    argv += ["--quick"] if args.quick else []
    table = compare(
        comparison,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        quiet=args.quiet,
        command=shlex.join([*argv, "--out", str(out)]),
    )
    print("\n".join(front_table(table)))
    for name in ("compare.parquet", "compare.csv", "compare.json", "pareto.md", "pareto.png"):
        if (out / name).is_file():
            print(f"wrote {out / name}")
    return 0
