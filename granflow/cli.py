"""The ``granflow`` command: run, resume, record, view and analyse scenes.

Exit codes: 0 success, 2 bad input (nothing written), 3 unstable run.
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import io
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

from . import __version__, checkpoint
from .errors import GranflowError, SceneError
from .extras import require
from .inputs import existing_file
from .io import write_json
from .lock import folder_lock
from .outputs import (
    check_new_file,
    check_writable_folder,
    default_folder,
    output_path,
    remove,
    stale_run_files,
)
from .params import describe_all, parameters_of
from .plugins import KINDS, PluginManager, default_manager
from .progress import PlacementProgress, Progress
from .scene import Scene, apply_override, builtin_scene_names, parse_override, remove_key
from .simulation import Simulation

if TYPE_CHECKING:
    from .record.viewer import Viewer


class _UsageError(GranflowError):
    """A command line argparse cannot read."""

    exit_code = 2


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit code 2, like every other."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{self.prog}: {message}")


# Options that take a number: a negative value after them is a value, not an option.
_NUMERIC_OPTIONS = {"--dt", "--steps", "--seed", "--kn-tolerance", "--delete-every"}


def _join_negative_numbers(argv: list[str]) -> list[str]:
    """``--dt -1e-4`` -> ``--dt=-1e-4``: argparse would take ``-1e-4`` for an option."""
    out: list[str] = []
    tokens = iter(argv)
    for token in tokens:
        if token in _NUMERIC_OPTIONS:
            value = next(tokens, None)
            if value is None:
                out.append(token)
                break
            out.append(f"{token}={value}")
        else:
            out.append(token)
    return out


def _add_set_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene key by its dotted path",
    )


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="granflow", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"granflow {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scene and write DIR/summary.json")
    run.add_argument("scene", nargs="?", help="built-in name or TOML path (default fig1)")
    run.add_argument("--steps", type=int, help="number of steps (scene.steps)")
    run.add_argument("--dt", type=float, help="time step (scene.dt)")
    run.add_argument("--seed", type=int, help="random seed (scene.seed)")
    _add_set_option(run)
    run.add_argument(
        "--unset",
        action="append",
        default=[],
        metavar="KEY",
        help="remove a scene key or table, e.g. forces.cundall",
    )
    run.add_argument("--out", type=str, help="output folder (default runs/SCENE)")
    run.add_argument(
        "--force", action="store_true", help="replace the files of an earlier run in --out"
    )
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument(
        "--resume",
        type=Path,
        metavar="RUN.mcap",
        help="continue from the last checkpoint of a record, into a new folder "
        "(--out; default: the record's folder name + '-resumed'); --steps, --out and "
        "observers.* keys may be given, nothing that changes the physics",
    )
    run.add_argument(
        "--no-record",
        action="store_true",
        help="write no run.mcap / run.rrd (unless the scene asks for them)",
    )
    run.add_argument(
        "--view",
        nargs="?",
        const="auto",
        choices=["auto", "desktop", "web"],
        metavar="desktop|web",
        help="watch the run live in a Rerun viewer: the desktop one where there is a display, "
        "else the web viewer on 127.0.0.1 (its URL is printed)",
    )

    sub.add_parser("scenes", help="list the built-in scenes")
    plugins = sub.add_parser(
        "plugins", help="list the installed plugins by kind, or one plugin's parameters"
    )
    plugins.add_argument("name", nargs="?", help="a plugin's name, e.g. hertz or outlet")

    plot = sub.add_parser(
        "plot",
        help="draw DIR/snapshots.npz as DIR/snapshots.png; with more run folders of the same "
        "scene, each panel also gives their mean count and its seed standard error",
    )
    plot.add_argument("run_dir", type=Path, metavar="DIR")
    plot.add_argument("ensemble", type=Path, nargs="*", metavar="DIR", help="more runs")

    analyze = sub.add_parser("analyze", help="the paper's measurements from a run.mcap alone")
    analyze.add_argument("record", type=Path, metavar="RUN.mcap")
    analyze.add_argument("--out", type=str, help="output folder (default: beside the record)")

    rerun = sub.add_parser("rerun", help="convert a run.mcap into a Rerun recording")
    rerun.add_argument("record", type=Path, metavar="RUN.mcap")
    rerun.add_argument(
        "--out", type=str, help="the .rrd to write (default: RUN-converted.rrd beside it)"
    )
    rerun.add_argument("--force", action="store_true", help="replace an existing --out")
    rerun.add_argument("--color-by", choices=["speed", "density"], default="speed")

    view = sub.add_parser("view", help="open a run (folder, .rrd or .mcap) in the Rerun viewer")
    view.add_argument("run", type=Path, metavar="RUN")
    view.add_argument(
        "--web", action="store_true", help="serve the web viewer on 127.0.0.1 and print its URL"
    )

    reproduce = sub.add_parser(
        "reproduce",
        help="run the paper's scenes as seed ensembles on Dask, check its claims",
        description="Every claim's ensemble runs as a study on the sweep engine: both cores "
        "by default, or a cluster with --scheduler. Finished runs under --runs are never run "
        "again, so an interrupted reproduce goes on where it stopped.",
    )
    reproduce.add_argument(
        "--out",
        type=str,
        help="where the table and figures go (default docs/results; with --quick "
        "runs/reproduce-quick/results, never docs/results)",
    )
    reproduce.add_argument(
        "--runs",
        type=str,
        help="where each ensemble's runs go (default runs/reproduce, or runs/reproduce-quick)",
    )
    reproduce.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    reproduce.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    reproduce.add_argument(
        "--only",
        action="append",
        metavar="LABEL",
        help="only these ensembles or studies (fig1, fig3_no_friction, waves, ...)",
    )
    reproduce.add_argument(
        "--quick",
        action="store_true",
        help="3,000 steps and 2 seeds each: checks the pipeline, not the physics",
    )
    reproduce.add_argument(
        "--readme",
        type=Path,
        metavar="README.md",
        help="also write the claims table between the results markers of this file",
    )

    export = sub.add_parser("export", help="write a scene for another code")
    export.add_argument("format", choices=["lammps"])
    export.add_argument("scene", help="built-in name or TOML path")
    _add_set_option(export)
    export.add_argument("--steps", type=int, help="steps to run (scene.steps)")
    export.add_argument("--out", type=str, help="output folder (default lammps/SCENE)")
    export.add_argument(
        "--kn-tolerance",
        type=float,
        default=0.0025,
        help="largest Hertz-force error of the per-type stiffness (0: exact)",
    )
    export.add_argument("--delete-every", type=int, help="steps between outlet deletions")
    _add_sweep_parser(sub)
    return parser


def _load(args: argparse.Namespace, name: str) -> Scene:
    overrides = list(args.overrides)
    for flag, key in (("steps", "scene.steps"), ("dt", "scene.dt"), ("seed", "scene.seed")):
        value = getattr(args, flag)
        if value is not None:
            overrides.append(f"{key}={value!r}")
    return Scene.load(name, overrides, args.unset)


def _with_recorders(scene: Scene) -> Scene:
    """The scene with an observer table (defaults) for every recorder that the plugins
    provide and that can be imported, where the scene has none."""
    manager = default_manager()
    recorders = manager.registry("recorder").loadable()
    _warn_broken(manager)
    absent = [name for name in recorders if name not in scene.table("observers")]
    return scene.with_overrides(**{f"observers.{name}": {} for name in absent}) if absent else scene


def _resumed(args: argparse.Namespace) -> tuple[Simulation, Path, int]:
    """A simulation continuing the record ``args.resume`` from its newest intact
    checkpoint (a warning says what a damaged record lost), its output folder and steps.
    What the command line gives besides may change the observers and the steps only."""
    from .record.reader import read_record

    record_path = existing_file(args.resume, "--resume")
    if args.out is None:  # beside the record's folder: runs/fig1 -> runs/fig1-resumed
        args.out = record_path.parent.with_name(record_path.parent.name + "-resumed")
    if args.out.resolve() == record_path.parent.resolve():
        raise SceneError("--out", str(args.out), "is the folder of the record being resumed")
    try:
        record = read_record(record_path)
        blob = record.last_checkpoint()
    except (ValueError, LookupError) as exc:
        raise SceneError("--resume", str(record_path), str(exc)) from None
    recorded = Scene(record.info.scene)
    if args.scene is not None and args.scene != recorded.name:
        raise SceneError(
            args.scene, str(record_path), f"the record is a run of scene {recorded.name!r}"
        )
    for flag in ("dt", "seed"):
        if getattr(args, flag) is not None:
            raise SceneError("--resume", f"--{flag}", "cannot change the physics of a recorded run")
    if args.steps is not None and args.steps <= 0:
        raise SceneError("--steps", args.steps, "must be >= 1")
    scene = None
    if args.overrides or args.unset or args.steps is not None:
        data = recorded.data
        for assignment in args.overrides:
            apply_override(data, *parse_override(assignment))
        for key in args.unset:
            remove_key(data, key)
        if args.steps is not None:  # the resumed run's scene ends where it will end
            data["scene"]["steps"] = checkpoint.read(blob)[0]["run"]["step"] + args.steps
        scene = Scene(data)
    sim = Simulation.from_checkpoint(blob, output_dir=args.out, scene=scene)
    if record.recovery.damaged:
        warnings.warn(
            f"{record_path} is {record.recovery.describe()}; resuming from step {sim.step}, "
            "the newest intact checkpoint",
            stacklevel=2,
        )
    steps = args.steps if args.steps is not None else sim.scene.steps - sim.step
    if steps <= 0:
        raise SceneError(
            "--steps", steps, f"the record is already at step {sim.step}; give --steps"
        )
    for observer in sim.observers:
        if hasattr(observer, "parent_run_id"):
            observer.parent_run_id = record.info.run_id
    return sim, args.out, steps


def _run(args: argparse.Namespace) -> int:
    with contextlib.ExitStack() as held:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            if args.resume is not None:
                sim, out, steps = _resumed(args)
            else:
                scene = _load(args, args.scene or "fig1")
                if not args.no_record:
                    scene = _with_recorders(scene)
                out = (
                    args.out
                    if args.out is not None
                    else default_folder("runs", scene.name, "scene.name")
                )
                placing = PlacementProgress() if not args.quiet and sys.stderr.isatty() else None
                sim = Simulation(scene, output_dir=out, placing=placing)
                steps = scene.steps
            # The folder is ours for the whole run, before anything in it is looked at or
            # removed: another run writing there is refused, and keeps its files.
            held.enter_context(folder_lock(out))
            stale = stale_run_files(out, args.force)
            sim.check_preflight()
        for warning in caught:
            print(f"granflow: warning: {warning.message}", file=sys.stderr)
        live = _live_viewer(sim, args.view) if args.view else None
        remove(stale)  # the new run is about to start: nothing of the old one stays beside it
        if not args.quiet and sys.stderr.isatty():
            sim.observers.append(Progress(steps))
        sim.start()
        sim.run(steps)
        summary = sim.finish()
        write_json(out / "summary.json", summary)
    print(
        f"{sim.scene.name}: {summary['steps']} steps, {summary['particles_remaining']} "
        f"particles left, {summary['particles_discharged']} discharged, "
        f"{summary['wall_time_s']:.1f} s ({summary['particle_steps_per_s']:.3g} "
        f"particle-steps/s) -> {out / 'summary.json'}"
    )
    if live is not None and live.web_url:
        print(f"the viewer stays at {live.web_url} (stop it with: kill {live.process.pid})")
    return 0


def _live_viewer(sim: Simulation, mode: str) -> Viewer:
    """Start a viewer and point the run's Rerun recorder at it."""
    from .record import viewer

    recorders = [o for o in sim.observers if hasattr(o, "stream_to")]
    if not recorders:
        raise SceneError("--view", mode, "needs the Rerun recording (leave out --no-record)")
    live = viewer.start(viewer.default_mode() if mode == "auto" else mode)
    for recorder in recorders:
        recorder.stream_to = live.grpc_url
    if live.web_url:
        print(f"watch the run at {live.web_url}", flush=True)
    return live


def _scenes() -> int:
    for name in builtin_scene_names():
        scene = Scene.load(name)
        print(f"{name:14s} {scene.data['scene'].get('description', '')}")
    return 0


def _plugins(name: str | None) -> int:
    manager = default_manager()
    if name is not None:
        return _plugin_parameters(manager, name)
    for kind in KINDS:
        names = ", ".join(sorted(manager.registry(kind).loadable()))
        print(f"{kind:12s} {names}")
    _warn_broken(manager)
    return 0


def _plugin_parameters(manager: PluginManager, name: str) -> int:
    """Every plugin called ``name``: its kinds, its description and each parameter's unit,
    range, default and description, from its declarations."""
    found: dict[type, list[str]] = {}
    for kind in KINDS:
        if name in manager.registry(kind):
            found.setdefault(manager.registry(kind)[name], []).append(kind)
    if not found:
        known = sorted({n for kind in KINDS for n in manager.registry(kind).loadable()})
        raise SceneError("plugins", name, f"no such plugin (installed: {', '.join(known)})")
    for cls, kinds in found.items():
        doc = " ".join((inspect.getdoc(cls) or "").split("\n\n")[0].split())
        print(f"{name} ({', '.join(kinds)}: {cls.__module__}.{cls.__qualname__}): {doc}")
        declared = parameters_of(cls)
        if declared is None:
            print(f"  parameters (not declared): {inspect.signature(cls)}")
        for line in describe_all(declared or {}):
            print(f"  {line}")
    return 0


def _warn_broken(manager: PluginManager) -> None:
    """One warning line on stderr for each plugin that could not be loaded."""
    for entry, error in manager.broken.items():
        print(f"granflow: warning: plugin {entry}: {error}", file=sys.stderr)


def _plot(args: argparse.Namespace) -> int:
    require("plot", "plot")
    from .plotting.snapshots import snapshot_figure

    runs = [args.run_dir, *args.ensemble] if args.ensemble else []
    path = snapshot_figure(args.run_dir, ensemble=runs)
    print(f"wrote {path}")
    return 0


def _read(path: Path):  # noqa: ANN202 - a RunRecord
    """The record at ``path``; one warning line says how much of it is used when it was cut
    short (a killed writer) or is damaged."""
    from .record.reader import read_record

    existing_file(path, "record")
    try:
        record = read_record(path)
    except ValueError as exc:
        raise SceneError("record", str(path), str(exc)) from None
    if not record.recovery.intact:
        print(
            f"granflow: warning: {path} is {record.recovery.describe()}; using what is intact",
            file=sys.stderr,
        )
    return record


def _analyze(args: argparse.Namespace) -> int:
    require("plot", "analyze")  # its figures: refused before anything is written
    from .analysis.report import analyze, write

    out = args.out if args.out is not None else Path(args.record).parent / "analysis"
    check_writable_folder(out)
    record = _read(args.record)
    analysis = analyze(record)
    warning = analysis.results.get("measurement_warning")
    if warning:
        print(f"granflow: warning: {warning}", file=sys.stderr)
    for path in write(analysis, out):
        print(f"wrote {path}")
    return 0


def _rerun(args: argparse.Namespace) -> int:
    from .record.rerun_convert import convert_record

    source = Path(args.record)
    out = args.out if args.out is not None else source.with_name(f"{source.stem}-converted.rrd")
    check_new_file(out, args.force)
    record = _read(source)
    print(f"wrote {convert_record(record, out, color_by=args.color_by)}")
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


def _view(args: argparse.Namespace) -> int:
    from .record import viewer

    target = _recording_in(Path(args.run))
    if target.suffix == ".mcap":
        converted = target.with_name(f"{target.stem}-converted.rrd")  # as `rerun` writes it
        if converted.exists():
            existing_file(converted, "run")
        else:
            from .record.rerun_convert import convert_record

            convert_record(_read(target), converted)
        target = converted
    shown = viewer.start("web" if args.web else "desktop", target)
    if shown.web_url:
        print(f"serving {target} at {shown.web_url} (stop it with: kill {shown.process.pid})")
    else:
        print(f"opened {target} in the Rerun viewer")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    require("sweep", "reproduce")
    from .paper import labels, run_all, write_report
    from .paper.readme import block as readme_block
    from .paper.readme import rows_of, update_readme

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
    written = write_report(done, out, quick=args.quick)
    if args.readme is not None:
        update_readme(args.readme, rows_of(out / "results.json"))
        written.append(args.readme)
    for path in written:
        print(f"wrote {path}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from .export import Exportable, write_lammps

    scene = Scene.load(args.scene, args.overrides)
    out = args.out if args.out is not None else default_folder("lammps", scene.name, "scene.name")
    check_writable_folder(out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the exported run does its own checking
        script = write_lammps(
            Exportable.build(scene),
            out,
            steps=args.steps,
            kn_tolerance=args.kn_tolerance,
            delete_every=args.delete_every,
        )
    print(f"wrote {script} (run it from {out} with: lmp -in {script.name})")
    return 0


# -- granflow sweep ------------------------------------------------------------------------
def _add_sweep_parser(sub: argparse._SubParsersAction) -> None:
    sweep = sub.add_parser("sweep", help="a study: parameter grid x seeds, run on Dask")
    sweep.add_argument("spec", nargs="?", help="a study TOML file or a built-in study name")
    sweep.add_argument("--list", action="store_true", help="list the built-in studies")
    sweep.add_argument("--plot", type=Path, metavar="DIR", help="draw the plots of a study")
    sweep.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    sweep.add_argument("--out", type=str, help="study folder (default runs/sweeps/NAME)")
    sweep.add_argument("--retries", type=int, default=2, help="retries of a lost run")
    sweep.add_argument("--quiet", action="store_true", help="no progress line")


def _sweep(args: argparse.Namespace) -> int:
    """``granflow sweep``: list, plot, or run a study and write its tables and plots."""
    require("sweep", "sweep")
    from . import study
    from .plotting import study as plots
    from .study import beverloo

    if args.list:
        for name in study.builtin_study_names():
            print(f"{name:12s} {study.load_spec(name).description}")
        return 0
    if args.plot is not None:
        beverloo.write_fits(args.plot, "--plot")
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
    fits = beverloo.write_fits(out)
    for path in [*([fits] if fits else []), *plots.write_plots(out, missing_ok=True)]:
        print(f"wrote {path}")
    return 0


def _escape_what_the_terminal_cannot_show() -> None:
    """A scene name an ASCII terminal cannot print is escaped (``\\xfc``), rather than
    raising after the run's files are written."""
    for stream in (sys.stdout, sys.stderr):
        if isinstance(stream, io.TextIOWrapper):
            stream.reconfigure(errors="backslashreplace")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    _escape_what_the_terminal_cannot_show()
    try:
        args = _parser().parse_args(_join_negative_numbers(sys.argv[1:] if argv is None else argv))
        for option in ("out", "runs"):  # outputs: an empty path is refused, not taken for .
            if isinstance(getattr(args, option, None), str):
                setattr(args, option, output_path(getattr(args, option), f"--{option}"))
        if args.command == "run":
            return _run(args)
        if args.command == "scenes":
            return _scenes()
        if args.command == "plugins":
            return _plugins(args.name)
        if args.command == "export":
            return _export(args)
        if args.command == "reproduce":
            return _reproduce(args)
        if args.command == "analyze":
            return _analyze(args)
        if args.command == "rerun":
            return _rerun(args)
        if args.command == "view":
            return _view(args)
        if args.command == "sweep":
            return _sweep(args)
        return _plot(args)
    except GranflowError as exc:
        print(f"granflow: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except MemoryError:
        print("granflow: error: the scene needs more memory than this machine has", file=sys.stderr)
        return 2
    except OSError as exc:  # a path the system refused: name it, in one line
        where = exc.filename if exc.filename is not None else "output"
        print(f"granflow: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("granflow: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
