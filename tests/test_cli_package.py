"""The command line as a package: one module per command, imported only when its command
runs, and one place that maps errors to exit codes."""

from __future__ import annotations

import errno
import importlib
import json
import subprocess
import sys

import pytest

from granflow.cli import COMMANDS
from granflow.cli.exits import reported
from granflow.errors import InstabilityError, SceneError

HEAVY = {"dask", "distributed", "pyarrow", "matplotlib", "mcap", "rerun"}


# The console script's entry point, called as the script calls it; then what was imported.
CONSOLE_SCRIPT = """
import json, sys
from importlib.metadata import entry_points
(script,) = entry_points(group="console_scripts", name="granflow")
sys.argv = ["granflow", *sys.argv[1:]]
code = script.load()()
print(json.dumps(sorted(sys.modules)))
sys.exit(code)
"""


def _imported(*args: str) -> set[str]:
    """The modules that ``granflow ARGS`` imports."""
    done = subprocess.run(
        [sys.executable, "-c", CONSOLE_SCRIPT, *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return set(json.loads(done.stdout.splitlines()[-1]))


def test_listing_the_scenes_imports_no_heavy_package_and_no_other_command() -> None:
    modules = _imported("scenes")
    assert "granflow.cli.scenes" in modules
    assert not {m.split(".")[0] for m in modules} & HEAVY
    others = {f"granflow.cli.{c.module}" for name, c in COMMANDS.items() if name != "scenes"}
    assert not others & modules


def test_a_command_imports_its_own_module_only() -> None:
    modules = _imported("plugins", "hertz")
    commands = {m for m in modules if m.startswith("granflow.cli.")}
    assert commands <= {"granflow.cli.plugins", "granflow.cli.common", "granflow.cli.exits"}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_is_a_module_that_adds_its_options_and_handles_them(name: str) -> None:
    module = importlib.import_module(f"granflow.cli.{COMMANDS[name].module}")
    assert callable(module.add_arguments) and callable(module.handle)


def test_errors_become_one_line_and_their_exit_code(capsys: pytest.CaptureFixture[str]) -> None:
    def raising(exc: BaseException):  # noqa: ANN202 - a command that ends with ``exc``
        def command() -> int:
            raise exc

        return command

    cases = [
        (SceneError("scene.dt", -1.0, "must be > 0"), 2, "error: scene.dt = -1.0: must be > 0"),
        (InstabilityError(7, "NaN"), 3, "error: unstable at step 7: NaN"),
        (MemoryError(), 2, "error: the scene needs more memory than this machine has"),
        (OSError(errno.ENOSPC, "No space left on device", "/full/run.mcap"), 2, "/full/run.mcap"),
        (OSError("refused"), 2, "error: output: refused"),
        (KeyboardInterrupt(), 130, "interrupted"),
    ]
    for exc, code, words in cases:
        assert reported(raising(exc)) == code
        (line,) = capsys.readouterr().err.splitlines()
        assert line.startswith("granflow: ") and words in line, line
    assert reported(lambda: 0) == 0
