"""How a command ends: its exit code, and every error as one line on stderr with the code
it maps to: a ``GranflowError``'s own (2 bad input, 3 an unstable run), 2 for too little
memory and for a path the system refused, 130 for Ctrl-C; never a traceback."""

from __future__ import annotations

import sys
from collections.abc import Callable

from ..errors import GranflowError


def reported(command: Callable[[], int]) -> int:
    """Run ``command`` and return its exit code, or the code of the error that ended it,
    said in one line."""
    try:
        return command()
    except GranflowError as exc:
        return _said(f"error: {exc}", exc.exit_code)
    except MemoryError:
        return _said("error: the scene needs more memory than this machine has", 2)
    except OSError as exc:  # a path the system refused: name it, in one line
        where = exc.filename if exc.filename is not None else "output"
        return _said(f"error: {where}: {exc.strerror or exc}", 2)
    except KeyboardInterrupt:
        return _said("interrupted", 130)


def _said(message: str, code: int) -> int:
    print(f"granflow: {message}", file=sys.stderr)
    return code
