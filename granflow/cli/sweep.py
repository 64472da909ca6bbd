"""``granflow sweep``: list the built-in studies, draw a study's plots, or run a study on
Dask and write its tables, its Beverloo and clogging fits and its plots."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import SceneError
from ..extras import require
from ..outputs import default_folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The study, or what to do instead, and where its runs go."""
    parser.add_argument("spec", nargs="?", help="a study TOML file or a built-in study name")
    parser.add_argument("--list", action="store_true", help="list the built-in studies")
    parser.add_argument("--plot", type=Path, metavar="DIR", help="draw the plots of a study")
    parser.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    parser.add_argument("--out", type=str, help="study folder (default runs/sweeps/NAME)")
    parser.add_argument("--retries", type=int, default=2, help="retries of a lost run")
    parser.add_argument("--quiet", action="store_true", help="no progress line")


def handle(args: argparse.Namespace) -> int:
    """List, plot, or run a study and write its tables and plots."""
    require("sweep", "sweep")
    from .. import study
    from ..plotting import study as plots
    from ..study import beverloo, clogging

    if args.list:
        for name in study.builtin_study_names():
            print(f"{name:12s} {study.load_spec(name).description}")
        return 0
    if args.plot is not None:
        beverloo.write_fits(args.plot, "--plot")
        clogging.write_clogging(args.plot, "--plot")
        for path in plots.write_plots(args.plot):
            print(f"wrote {path}")
        return 0
    if args.spec is None:
        raise SceneError("spec", None, "give a study TOML file or name (--list shows them)")
    if args.workers is not None and args.workers < 1:
        raise SceneError("--workers", args.workers, "must be >= 1")
    if args.retries < 0:
        raise SceneError("--retries", args.retries, "must be >= 0")
    spec = study.load_spec(args.spec)
    out = (
        args.out if args.out is not None else default_folder("runs/sweeps", spec.name, "sweep.name")
    )
    table = study.sweep(
        spec,
        out=out,
        workers=args.workers,
        retries=args.retries,
        quiet=args.quiet,
        scheduler=args.scheduler,
    )
    failed = [r for r in table.to_pylist() if r["status"] == "failed"]
    print(
        f"{spec.name}: {table.num_rows} runs, {len(failed)} failed -> "
        f"{out / 'results.parquet'}, {out / 'aggregate.parquet'}"
    )
    for r in failed[:5]:
        where = ", ".join(f"{c} = {r[c]}" for c in ["seed", *spec.columns])
        print(f"granflow: failed run ({where}): {r['error']}", file=sys.stderr)
    fits = [beverloo.write_fits(out), clogging.write_clogging(out)]
    for path in [*(p for p in fits if p), *plots.write_plots(out, missing_ok=True)]:
        print(f"wrote {path}")
    return 0
