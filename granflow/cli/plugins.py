"""``granflow plugins [NAME]``: the installed plugins by kind, or one plugin's parameters
from its declarations; a warning line for each plugin that could not be loaded."""

from __future__ import annotations

import argparse
import inspect

from ..errors import SceneError
from ..params import describe_all, parameters_of
from ..plugins import KINDS, PluginManager, default_manager
from .common import warn


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The plugin to describe, if one."""
    parser.add_argument("name", nargs="?", help="a plugin's name, e.g. hertz or outlet")


def handle(args: argparse.Namespace) -> int:
    """Every kind's plugins, or every plugin called ``args.name``."""
    manager = default_manager()
    if args.name is not None:
        return _parameters(manager, args.name)
    for kind in KINDS:
        names = ", ".join(sorted(manager.registry(kind).loadable()))
        print(f"{kind:12s} {names}")
    for entry, error in manager.broken.items():
        warn(f"plugin {entry}: {error}")
    return 0


def _parameters(manager: PluginManager, name: str) -> int:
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
