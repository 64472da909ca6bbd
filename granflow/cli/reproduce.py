"""``granflow reproduce``: the paper's claims, each checked against its seed ensemble run as
a study, written as a table, numbers and figures (and the README's Results table)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import SceneError
from ..extras import require
from ..inputs import existing_file
from ..outputs import check_writable_folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Where the results and the runs go, which ensembles, on which workers."""
    parser.add_argument(
        "--out",
        type=str,
        help="where the table and figures go (default docs/results; with --quick "
        "runs/reproduce-quick/results, never docs/results)",
    )
    parser.add_argument(
        "--runs",
        type=str,
        help="where each ensemble's runs go (default runs/reproduce, or runs/reproduce-quick)",
    )
    parser.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    parser.add_argument(
        "--only",
        action="append",
        metavar="LABEL",
        help="only these ensembles or studies (fig1, fig3_no_friction, waves, ...)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="3,000 steps and 2 seeds each: checks the pipeline, not the physics",
    )
    parser.add_argument(
        "--readme",
        type=Path,
        metavar="README.md",
        help="also write the claims table between the results markers of this file",
    )


def handle(args: argparse.Namespace) -> int:
    """Check everything given, then run what is missing and write the report."""
    require("sweep", "reproduce")
    from ..paper import labels, run_all, write_report
    from ..paper.readme import block as readme_block
    from ..paper.readme import rows_of, update_readme

    known = labels()
    for label in args.only or []:
        if label not in known:
            raise SceneError("--only", label, f"unknown ensemble (known: {', '.join(known)})")
    if args.workers is not None and args.workers < 1:
        raise SceneError("--workers", args.workers, "must be >= 1")
    default_runs = Path("runs/reproduce-quick" if args.quick else "runs/reproduce")
    runs_dir = args.runs if args.runs is not None else default_runs
    out = (
        args.out
        if args.out is not None
        else (runs_dir / "results" if args.quick else Path("docs/results"))
    )
    check_writable_folder(out)
    check_writable_folder(runs_dir, "--runs")
    if args.readme is not None:
        if args.quick:
            raise SceneError("--readme", str(args.readme), "a quick reproduce measures nothing")
        existing_file(args.readme, "--readme")
        readme_block(args.readme.read_text("utf-8"))
    done = run_all(
        runs_dir, quick=args.quick, only=args.only, workers=args.workers, scheduler=args.scheduler
    )
    written = write_report(done, out, quick=args.quick, keep=bool(args.only))
    if args.readme is not None:
        update_readme(args.readme, rows_of(out / "results.json"))
        written.append(args.readme)
    for path in written:
        print(f"wrote {path}")
    return 0
