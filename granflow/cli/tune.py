"""``granflow tune``: the neighbour list's skin with the least measured time per step
(``granflow.tune``), printed as a table and, with ``--write``, a scene that sets it."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import SceneError
from ..scene import Scene
from ..scene_text import to_toml
from ..tune import LADDER, ROUNDS, STEPS, Tuning, cpu_timed, tune
from .common import add_set_option


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The scene, the ladder, how long each skin is timed, and where the tuned scene goes."""
    parser.add_argument("scene", nargs="?", help="built-in name or TOML path (default fig1)")
    add_set_option(parser)
    parser.add_argument(
        "--unset", action="append", default=[], metavar="KEY", help="remove a scene key or table"
    )
    parser.add_argument(
        "--skins",
        metavar="S1,S2,...",
        help="the skins to time, lengths as the scene gives them (default: "
        f"{', '.join(f'{s:g}' for s in LADDER)} d0); the scene's own is always timed too",
    )
    parser.add_argument(
        "--steps", type=int, default=STEPS, help=f"steps timed per skin and round ({STEPS})"
    )
    parser.add_argument("--rounds", type=int, default=ROUNDS, help=f"alternating rounds ({ROUNDS})")
    parser.add_argument(
        "--warmup",
        type=int,
        help="steps run before the timing (default: a free fall over the height of the "
        "particles, so that they have landed, at most half the scene's steps)",
    )
    parser.add_argument(
        "--clock",
        choices=["wall", "cpu"],
        default="wall",
        help="time by the wall clock (default) or by the process's CPU time, which other "
        "jobs on a shared machine do not inflate (one thread only)",
    )
    parser.add_argument("--write", type=Path, metavar="FILE", help="write the tuned scene here")
    parser.add_argument("--force", action="store_true", help="replace an existing --write FILE")


def handle(args: argparse.Namespace) -> int:
    """Tune, print the table and the best skin, write the scene if asked."""
    name = args.scene or "fig1"
    scene = Scene.load(name, args.overrides, args.unset)
    if args.write is not None:
        _check_target(args.write, name, args.force)
    if args.warmup is not None and args.warmup < 0:
        raise SceneError("--warmup", args.warmup, "must be >= 0")
    skins = None if args.skins is None else _ladder(args.skins)
    measure = cpu_timed if args.clock == "cpu" else None  # None: the wall clock
    tuning = tune(scene, skins, args.steps, args.rounds, args.warmup, measure=measure)
    best = tuning.best
    print(
        f"{scene.name}: from step {tuning.warmup}, {best.steps} steps per skin, best of "
        f"{tuning.rounds} alternating rounds by the {args.clock} clock"
    )
    print("\n".join(tuning.table()))
    print(
        f"best skin: {best.skin:g} ({tuning.speedup:.2f}x the speed at the baseline skin "
        f"{tuning.baseline:g})"
    )
    if args.write is not None:
        tuned = scene.with_overrides(**{"neighbours.skin": best.skin})
        args.write.parent.mkdir(parents=True, exist_ok=True)
        args.write.write_text(_header(name, tuning, args.clock) + to_toml(tuned.to_dict()), "utf-8")
        print(f"-> {args.write}")
    return 0


def _ladder(text: str) -> list[float]:
    """``"0.1, 0.2,0.4"`` -> [0.1, 0.2, 0.4]; what is not a number is refused, naming it."""
    skins = []
    for token in (t.strip() for t in text.split(",")):
        if not token:
            continue
        try:
            skins.append(float(token))
        except ValueError:
            raise SceneError("--skins", token, "must be a number (a length)") from None
    return skins


def _check_target(path: Path, scene: str, force: bool) -> None:
    """``--write`` never replaces the scene it tunes, nor another file unless ``force``."""
    if Path(scene).exists() and path.resolve() == Path(scene).resolve():
        raise SceneError("--write", str(path), "is the scene being tuned: write a new file")
    if path.is_dir():
        raise SceneError("--write", str(path), "is a directory")
    if path.exists() and not force:
        raise SceneError("--write", str(path), "exists (--force replaces it)")


def _header(source: str, tuning: Tuning, clock: str) -> str:
    """Comment lines saying where the skin came from, and the table it was chosen from."""
    lines = [
        f"# {source} with the neighbour list's skin chosen by granflow tune: "
        f"{tuning.best.skin:g} ({tuning.speedup:.2f}x the speed at {tuning.baseline:g})",
        f"# measured from step {tuning.warmup}, {tuning.best.steps} steps per skin, best of "
        f"{tuning.rounds} alternating rounds by the {clock} clock, on the machine that ran it:",
        *(f"#   {line}" for line in tuning.table()),
    ]
    return "\n".join(lines) + "\n\n"
