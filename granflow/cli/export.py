"""``granflow export lammps SCENE``: the scene as a LAMMPS input (script and data file)."""

from __future__ import annotations

import argparse
import warnings

from ..outputs import check_writable_folder, default_folder
from ..scene import Scene
from .common import add_set_option


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The format, the scene and how it is written."""
    parser.add_argument("format", choices=["lammps"])
    parser.add_argument("scene", help="built-in name or TOML path")
    add_set_option(parser)
    parser.add_argument("--steps", type=int, help="steps to run (scene.steps)")
    parser.add_argument("--out", type=str, help="output folder (default lammps/SCENE)")
    parser.add_argument(
        "--kn-tolerance",
        type=float,
        default=0.0025,
        help="largest Hertz-force error of the per-type stiffness (0: exact)",
    )
    parser.add_argument("--delete-every", type=int, help="steps between outlet deletions")


def handle(args: argparse.Namespace) -> int:
    """Build the scene and write it for LAMMPS; say how to run it."""
    from ..export import Exportable, write_lammps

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
