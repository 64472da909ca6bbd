"""``granflow scenes``: the built-in scenes, each with its description."""

from __future__ import annotations

import argparse

from ..scene import Scene, builtin_scene_names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """None: the listing takes no options."""


def handle(args: argparse.Namespace) -> int:
    """One line per built-in scene: its name and description."""
    for name in builtin_scene_names():
        scene = Scene.load(name)
        print(f"{name:14s} {scene.data['scene'].get('description', '')}")
    return 0
