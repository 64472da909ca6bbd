"""The README's plugin package, installed for real by pip and used by the command line."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
MODULE_END = "plugins = granflow.PluginManager()"


def readme_package(root: Path) -> Path:
    """``my_cohesion/`` as the README describes it: its ``pyproject.toml`` block, and the
    module made of the cohesion example up to its first use."""
    text = README.read_text()
    (example,) = [b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "Cohesion" in b]
    (pyproject,) = [b for b in re.findall(r"```toml\n(.*?)```", text, re.S) if "my-cohesion" in b]
    package = root / "my_cohesion"
    package.mkdir()
    (package / "pyproject.toml").write_text(pyproject)
    (package / "my_cohesion.py").write_text(example[: example.index(MODULE_END)])
    return package


def granflow(site: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(site))
    return subprocess.run(
        [sys.executable, "-m", "granflow", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=site.parent,
        timeout=120,
    )


def test_the_readme_plugin_package_installs_and_runs(tmp_path: Path) -> None:
    site = tmp_path / "site"
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site)]
        + [str(readme_package(tmp_path))],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr
    listing = granflow(site, "plugins")
    assert listing.returncode == 0 and listing.stderr == "", listing.stderr
    (force_laws,) = [line for line in listing.stdout.splitlines() if line.startswith("force_law")]
    assert "cohesion" in force_laws.split(maxsplit=1)[1].split(", ")
    out = tmp_path / "run"
    run = granflow(
        site,
        "run",
        "two_discs",
        "--set",
        "forces.cohesion.f0=1000",
        "--no-record",
        "--out",
        str(out),
    )
    assert run.returncode == 0, run.stderr
    assert "Cohesion" in json.loads((out / "summary.json").read_text())["force_laws"]
