"""The optional extras (``pip install 'granflow[NAME]'``): what each brings, and the check a
command makes before it does anything, so that a missing one is one line naming the extra."""

from __future__ import annotations

import importlib

from .errors import SceneError

EXTRAS = {"sweep": ("dask", "distributed", "pyarrow"), "plot": ("matplotlib",)}


class MissingExtra(SceneError, ImportError):
    """A module of an optional extra that cannot be imported (exit code 2). An ImportError
    too, so that code which skips what it cannot draw skips it."""


def require(extra: str, command: str) -> None:
    """Import every module of ``extra``; a ``MissingExtra`` naming ``command``, the module
    and what to install where one cannot be imported."""
    for module in EXTRAS[extra]:
        try:
            importlib.import_module(module)
        except ImportError:
            reason = f"not installed; the {extra} extra brings it: pip install 'granflow[{extra}]'"
            raise MissingExtra(command, module, reason) from None
