"""The README's plugin package, installed for real by pip and used by the command line:
its law in a run, and in ``granflow compare --quick`` as a user's model."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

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


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder the README's package is pip-installed into (``--target``), once for the
    module's tests; on ``PYTHONPATH`` it is an installed package with its entry point."""
    root = tmp_path_factory.mktemp("plugin_package")
    target = root / "site"
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target)]
        + [str(readme_package(root))],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr
    return target


def granflow(site: Path, *args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(site))
    return subprocess.run(
        [sys.executable, "-m", "granflow", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=site.parent,
        timeout=timeout,
    )


def test_the_readme_plugin_package_installs_and_runs(site: Path, tmp_path: Path) -> None:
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


COLUMNS = ("model", "integrator", "dt", "dtype", "case", "error", "cost")
CASES = {
    "collision.restitution",
    "collision.contact_time",
    "gas.energy",
    "hopper.discharge_rate",
    "hopper.probe_variance",
}


def test_compare_quick_on_the_installed_law(site: Path, tmp_path: Path) -> None:
    model = tmp_path / "sticky.toml"
    model.write_text(
        "[forces.hertz]\nY = 1e6\n[forces.normal_dashpot]\ngamma = 100.0\n"
        "[forces.cohesion]\nf0 = 1.0\n"
    )
    out = tmp_path / "compare"
    done = granflow(
        site, "compare", str(model), "--quick", "--workers", "2", "--out", str(out), timeout=240
    )
    assert done.returncode == 0, done.stderr
    rows = pq.read_table(out / "compare.parquet").to_pylist()
    assert set(COLUMNS) <= set(rows[0])
    dts = (2e-4, 4e-4)  # --quick: velocity Verlet at two dts, in double precision
    combinations = [(r["model"], r["integrator"], r["dt"], r["dtype"], r["case"]) for r in rows]
    expected = {("sticky", "velocity_verlet", dt, "float64", c) for dt in dts for c in CASES}
    assert sorted(combinations) == sorted(expected)  # one row per combination
    assert (out / "compare.csv").read_text().count("\n") == len(rows) + 1
    for r in rows:
        assert r["status"] == "ok", r
        assert math.isfinite(r["error"]) and r["error"] >= 0, r
        assert math.isfinite(r["cost"]) and r["cost"] > 0, r
        assert r["closed_form"] is None or math.isnan(r["closed_form"])  # no closed form known
        assert r["seed"] == (None if r["case"].startswith("collision") else 7)
    for case in CASES:
        members = [r for r in rows if r["case"] == case]
        front = [r for r in members if r["front"]]
        assert front
        for f in front:  # nothing beats a front point in both
            assert not any(
                o["cost"] <= f["cost"]
                and o["error"] <= f["error"]
                and (o["cost"] < f["cost"] or o["error"] < f["error"])
                for o in members
            )
        printed = [line for line in done.stdout.splitlines() if line.startswith(f"| {case} ")]
        assert len(printed) == len(front)
    assert (out / "pareto.png").stat().st_size > 0
    assert "granflow compare" in (out / "pareto.md").read_text()
