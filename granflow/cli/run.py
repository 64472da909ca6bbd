"""``granflow run``: a scene, or a record continued (``--resume``), run into DIR by the run
driver (``granflow.driver``), optionally watched live (``--view``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from .. import driver
from ..errors import SceneError
from ..outputs import default_folder
from ..progress import PlacementProgress, Progress
from ..record.recorder import LiveRecorder
from ..scene import Scene
from .common import add_set_option, warn

if TYPE_CHECKING:
    from ..record.viewer import Viewer


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The scene, what may change in it, where the run goes and how it is watched."""
    parser.add_argument("scene", nargs="?", help="built-in name or TOML path (default fig1)")
    parser.add_argument("--steps", type=int, help="number of steps (scene.steps)")
    parser.add_argument("--dt", type=float, help="time step (scene.dt)")
    parser.add_argument("--seed", type=int, help="random seed (scene.seed)")
    add_set_option(parser)
    parser.add_argument(
        "--unset",
        action="append",
        default=[],
        metavar="KEY",
        help="remove a scene key or table, e.g. forces.cundall",
    )
    parser.add_argument("--out", type=str, help="output folder (default runs/SCENE)")
    parser.add_argument(
        "--force", action="store_true", help="replace the files of an earlier run in --out"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="RUN.mcap",
        help="continue from the last checkpoint of a record, into a new folder "
        "(--out; default: the record's folder name + '-resumed'); --steps, --out and "
        "observers.* keys may be given, nothing that changes the physics",
    )
    parser.add_argument(
        "--no-record",
        action="store_true",
        help="write no run.mcap / run.rrd (unless the scene asks for them)",
    )
    parser.add_argument(
        "--view",
        nargs="?",
        const="auto",
        choices=["auto", "desktop", "web"],
        metavar="desktop|web",
        help="watch the run live in a Rerun viewer: the desktop one where there is a display, "
        "else the web viewer on 127.0.0.1 (its URL is printed)",
    )


def handle(args: argparse.Namespace) -> int:
    """Run, print the warnings before and the summary line after."""
    with driver.prepared(lambda: _launch(args), force=args.force) as run:
        for message in run.warnings:
            warn(message)
        tuning = run.simulation.skin_tuning
        if tuning is not None:
            print(
                f'neighbours.skin = "auto": {tuning.best.skin:g}, {tuning.speedup:.2f}x the '
                f"speed at {tuning.baseline:g} from step {tuning.warmup} of a copy "
                "(summary.json keeps the trials)",
                flush=True,
            )
        live = _live_viewer(run, args.view) if args.view else None
        watching = [Progress(run.steps)] if not args.quiet and sys.stderr.isatty() else []
        summary = run.go(observers=watching)
    print(
        f"{run.simulation.scene.name}: {summary['steps']} steps, "
        f"{summary['particles_remaining']} particles left, {summary['particles_discharged']} "
        f"discharged, {summary['wall_time_s']:.1f} s ({summary['particle_steps_per_s']:.3g} "
        f"particle-steps/s) -> {run.folder / driver.SUMMARY}"
    )
    if live is not None and live.web_url:
        print(f"the viewer stays at {live.web_url} (stop it with: kill {live.process.pid})")
    return 0


def _load(args: argparse.Namespace, name: str) -> Scene:
    """The scene ``name`` with ``--set``, ``--unset``, ``--steps``, ``--dt`` and ``--seed``."""
    overrides = list(args.overrides)
    for flag, key in (("steps", "scene.steps"), ("dt", "scene.dt"), ("seed", "scene.seed")):
        value = getattr(args, flag)
        if value is not None:
            overrides.append(f"{key}={value!r}")
    return Scene.load(name, overrides, args.unset)


def _launch(args: argparse.Namespace) -> driver.Launch:
    """The run the command line asks for: a scene's, or a record's continued."""
    if args.resume is not None:
        for flag in ("dt", "seed"):  # a resumed run keeps the physics of its record
            if getattr(args, flag) is not None:
                why = "cannot change the physics of a recorded run"
                raise SceneError("--resume", f"--{flag}", why)
        return driver.resumed(
            args.resume, args.out, args.overrides, args.unset, args.steps, args.scene
        )
    scene = _load(args, args.scene or "fig1")
    out = args.out if args.out is not None else default_folder("runs", scene.name, "scene.name")
    placing = PlacementProgress() if not args.quiet and sys.stderr.isatty() else None
    return driver.fresh(scene, out, record=not args.no_record, placing=placing)


def _live_viewer(run: driver.Prepared, mode: str) -> Viewer:
    """Start a viewer and point the run's live recorders at it."""
    from ..record import viewer

    # a class to look recorders up by, never instantiated (what type-abstract guards against)
    recorders = run.recorders(LiveRecorder)  # type: ignore[type-abstract]
    if not recorders:
        raise SceneError("--view", mode, "needs the Rerun recording (leave out --no-record)")
    live = viewer.start(viewer.default_mode() if mode == "auto" else mode)
    for recorder in recorders:
        recorder.stream(live.grpc_url)
    if live.web_url:
        print(f"watch the run at {live.web_url}", flush=True)
    return live
