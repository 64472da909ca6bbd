"""The recorders are a plugin apart from the physics: lazily imported, never fatal to it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import granflow
from granflow.driver import with_recorders
from granflow.errors import PluginError
from granflow.plugins import PluginManager

BUILD_WITHOUT_RECORDING = """
import sys
import granflow
from granflow.plugins import KINDS, PluginManager
manager = PluginManager()
for kind in KINDS:
    manager.registry(kind)
granflow.Simulation(granflow.load_scene("two_discs"), plugins=manager).run(10)
print(sorted(name for name in ("mcap", "rerun") if name in sys.modules))
"""

WITHOUT_RERUN = "import sys; sys.modules['rerun'] = None; from granflow.cli import main; "


def python(code: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120
    )


def test_a_run_that_does_not_record_imports_neither_mcap_nor_rerun() -> None:
    result = python(BUILD_WITHOUT_RECORDING)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_the_recorders_come_from_their_own_entry_point() -> None:
    manager = PluginManager()
    names = {name for name, _ in manager.pm.list_name_plugin()}
    assert {"builtins", "builtins_record"} <= names
    assert set(manager.registry("recorder")) == {"mcap", "rerun"}
    assert {"mcap", "rerun"} <= set(manager.registry("observer"))
    scene = with_recorders(granflow.load_scene("two_discs"))
    assert {"mcap", "rerun"} <= set(scene.table("observers"))


def test_without_rerun_the_physics_runs_and_the_listing_names_the_broken_entry_point(
    tmp_path: Path,
) -> None:
    run = python(
        WITHOUT_RERUN + "sys.exit(main(sys.argv[1:]))",
        "run",
        "two_discs",
        "--no-record",
        "--out",
        str(tmp_path / "run"),
    )
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "run" / "summary.json").is_file()
    listing = python(WITHOUT_RERUN + "sys.exit(main(['plugins']))")
    assert listing.returncode == 0, listing.stderr
    assert "hertz" in listing.stdout and "velocity_verlet" in listing.stdout
    (warning,) = listing.stderr.splitlines()
    assert warning.startswith("granflow: warning: plugin builtins_record = granflow_builtins.")
    assert "rerun" in warning


def test_a_recorded_run_without_rerun_records_mcap_and_says_why(tmp_path: Path) -> None:
    run = python(
        WITHOUT_RERUN + "sys.exit(main(sys.argv[1:]))",
        "run",
        "two_discs",
        "--steps",
        "100",
        "--out",
        str(tmp_path),
    )
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "run.mcap").is_file()
    assert not (tmp_path / "run.rrd").exists()
    (warning,) = run.stderr.splitlines()
    assert "builtins_record" in warning and "rerun" in warning


class Lazy:
    @granflow.hookimpl
    def granflow_force_laws(self) -> dict:
        return {"lazy_hooke": "granflow_builtins.forces:Hooke", "nowhere": "no_such_module:X"}


def test_a_registry_imports_a_reference_when_it_is_looked_up() -> None:
    manager = PluginManager()
    manager.register(Lazy(), name="lazy")
    registry = manager.registry("force_law")
    assert {"lazy_hooke", "nowhere"} <= set(registry)
    assert registry["lazy_hooke"].__name__ == "Hooke"
    with pytest.raises(PluginError, match="lazy: force_law 'nowhere' = no_such_module:X"):
        registry["nowhere"]
    assert "nowhere" not in registry.loadable()
    assert "no_such_module" in manager.broken["lazy"]
