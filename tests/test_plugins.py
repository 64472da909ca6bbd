"""Plugin discovery through entry points, registries and misuse."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

import granflow
from granflow.errors import PluginError
from granflow.plugins import PluginManager

STICTION = """
import granflow

class Stiction(granflow.ForceLaw):
    \"\"\"Adds a constant tangential drag while touching (test plugin).\"\"\"
    phase = "tangential"

    def __init__(self, f0: float = 1.0) -> None:
        self.f0 = f0

    def add_forces(self, contacts):
        contacts.ft -= self.f0 * contacts.touch
"""

# the law published by a module-level hook function
PLUGIN_SOURCE = STICTION + textwrap.dedent(
    """
    @granflow.hookimpl
    def granflow_force_laws():
        return {"stiction": Stiction}
    """
)

# the same law published by a plugin class, and by an instance of it
CLASS_SOURCE = STICTION + textwrap.dedent(
    """
    class StictionPlugin:
        @granflow.hookimpl
        def granflow_force_laws(self):
            return {"stiction": Stiction}

    INSTANCE = StictionPlugin()
    """
)


def install_fake_distribution(root: Path, module: str, source: str, value: str = "") -> None:
    """A module plus a .dist-info that declares ``value`` (the module by default) in the
    ``granflow`` entry-point group, as ``pip install`` of a user's plugin package would."""
    (root / f"{module}.py").write_text(source)
    info = root / f"{module}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {module}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[granflow]\n{module} = {value or module}\n")


def test_builtins_come_through_the_entry_point() -> None:
    manager = PluginManager()
    assert "builtins" in {name for name, _ in manager.pm.list_name_plugin()}
    assert {"hertz", "hooke", "normal_dashpot", "viscous_shear", "cundall"} <= set(
        manager.registry("force_law")
    )
    assert set(manager.registry("integrator")) >= {
        "velocity_verlet",
        "gear5",
        "semi_implicit_euler",
    }


def test_a_user_plugin_is_found_through_its_entry_point(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    install_fake_distribution(tmp_path, "gf_stiction_plugin", PLUGIN_SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    manager = PluginManager()
    assert "stiction" in manager.registry("force_law")
    scene = granflow.load_scene("two_discs", ["forces.stiction.f0=2.0"])
    sim = granflow.Simulation(scene, plugins=manager)
    assert "Stiction" in sim.summary()["force_laws"]
    sim.run(2500)  # the discs are touching now
    assert sim.engine.pairs.touch.any()
    assert np.all(sim.engine.pairs.ft[sim.engine.pairs.touch] == -2.0)


def test_a_misspelled_hook_is_caught_at_registration() -> None:
    class Typo:
        @granflow.hookimpl
        def granflow_force_lawz(self) -> dict:
            return {}

    manager = PluginManager()
    with pytest.raises(PluginError, match="granflow_force_lawz"):
        manager.register(Typo())


def test_a_name_provided_twice_is_refused() -> None:
    class Again:
        @granflow.hookimpl
        def granflow_force_laws(self) -> dict:
            return {"hertz": object}

    manager = PluginManager()
    manager.register(Again(), name="again")
    with pytest.raises(PluginError, match="hertz"):
        manager.registry("force_law")


def test_observers_are_the_one_channel_for_watching_a_run() -> None:
    """There are no run-level notification hooks: a plugin that implements one is refused
    as a hook granflow does not know, naming it."""

    class Listener:
        @granflow.hookimpl
        def granflow_run_started(self, simulation) -> None:  # noqa: ANN001
            pass

    with pytest.raises(PluginError, match="granflow_run_started"):
        PluginManager().register(Listener())


@pytest.mark.parametrize("attr", ["StictionPlugin", "INSTANCE"])
def test_an_entry_point_may_name_a_plugin_class_or_instance(
    attr: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    install_fake_distribution(tmp_path, "gf_stiction_cls", CLASS_SOURCE, f"gf_stiction_cls:{attr}")
    monkeypatch.syspath_prepend(str(tmp_path))
    manager = PluginManager()
    assert manager.broken == {}
    assert "stiction" in manager.registry("force_law")


def test_a_module_without_hooks_is_reported_with_the_class_it_holds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    install_fake_distribution(tmp_path, "gf_stiction_mod", CLASS_SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    manager = PluginManager()
    assert "stiction" not in manager.registry("force_law")
    (message,) = manager.broken.values()
    assert "no granflow hook" in message
    assert "gf_stiction_mod:StictionPlugin" in message
    assert "hertz" in manager.registry("force_law")


def test_a_plugin_that_fails_to_import_is_kept_apart(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    install_fake_distribution(tmp_path, "gf_broken", "import not_a_module_anywhere\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    manager = PluginManager()
    assert manager.broken == {
        "gf_broken = gf_broken": "ModuleNotFoundError: No module named 'not_a_module_anywhere'"
    }
    sim = granflow.Simulation(granflow.load_scene("two_discs"), plugins=manager)
    sim.run(10)
    with pytest.raises(granflow.SceneError, match="gf_broken = gf_broken"):
        granflow.Simulation(
            granflow.load_scene("two_discs", ["forces.stiction.f0=1"]), plugins=manager
        )


def test_a_failed_registration_leaves_the_manager_usable() -> None:
    class Typo:
        @granflow.hookimpl
        def granflow_force_lawz(self) -> dict:
            return {}

    class Fine:
        @granflow.hookimpl
        def granflow_force_laws(self) -> dict:
            return {"fine": object}

    manager = PluginManager()
    with pytest.raises(PluginError):
        manager.register(Typo())
    manager.register(Fine())
    assert "fine" in manager.registry("force_law")


def test_a_second_plugin_of_the_same_name_is_refused_and_takes_nothing_from_the_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    labels = {f"twin = {module}" for module in ("gf_twin_a", "gf_twin_b")}
    for module in ("gf_twin_a", "gf_twin_b"):
        install_fake_distribution(tmp_path, module, PLUGIN_SOURCE)
        (tmp_path / f"{module}-0.1.dist-info" / "entry_points.txt").write_text(
            f"[granflow]\ntwin = {module}\n"
        )
    monkeypatch.syspath_prepend(str(tmp_path))
    manager = PluginManager()
    (refused,) = manager.broken
    assert "already registered" in manager.broken[refused]
    (winner,) = labels - {refused}

    class Again:
        @granflow.hookimpl
        def granflow_force_laws(self) -> dict:
            return {"stiction": object}

    manager.register(Again(), name="again")
    with pytest.raises(PluginError, match="stiction") as twice:
        manager.registry("force_law")
    assert winner in str(twice.value) and refused not in str(twice.value)
