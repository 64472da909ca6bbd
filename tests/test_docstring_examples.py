"""The ``>>>`` examples in granflow's docstrings run as written, like the README's.

Every module of ``granflow`` and ``granflow_builtins`` whose source holds an example is found
from the files, so an example added anywhere runs without editing this test; a module with
none is never imported here.
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {
    "granflow": ROOT / "granflow",
    "granflow_builtins": ROOT / "plugins" / "granflow_builtins",
}


def _modules_with_examples() -> list[str]:
    names = []
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            if path.name == "__main__.py" or ">>>" not in path.read_text():
                continue
            parts = path.relative_to(folder).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            names.append(".".join((package, *parts)))
    return names


MODULES = _modules_with_examples()


def test_docstrings_have_examples() -> None:
    assert {"granflow.params", "granflow.triggers", "granflow.geometry"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name: str) -> None:
    module = importlib.import_module(name)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report: list[str] = []
    for test in doctest.DocTestFinder(exclude_empty=True).find(module, name):
        runner.run(test, out=report.append)
    result = runner.summarize(verbose=False)
    assert result.attempted > 0, f"{name} mentions '>>>' but holds no runnable example"
    assert result.failed == 0, "".join(report)
