"""Plugins' LAMMPS mappings live with the exporter: a user's subclass of a built-in exports as
the built-in does, a user's package maps its own classes through ``granflow_lammps_mappings``,
what cannot be expressed is refused in one line naming the scene field and the plugin's class,
and no physics plugin imports the exporter."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from granflow_builtins.forces import Hertz, NormalDashpot
from granflow_builtins.integrators import VelocityVerlet
from test_export_lammps_pinned import exported, pinned_scene

import granflow
from granflow.errors import PluginError, SceneError
from granflow.export import Exportable, write_lammps
from granflow.export.lammps_model import LammpsContact, NormalModel, NotExpressible

CORE = Path(granflow.__file__).parent


def manager_with(
    kind: str, plugins: dict[str, type], mappings: dict[type, Callable[..., Any]] | None = None
) -> granflow.PluginManager:
    """The default plugins plus ``plugins`` and their LAMMPS ``mappings``, registered as a
    user's package would."""

    class Provider:
        @granflow.hookimpl
        def granflow_force_laws(self) -> dict[str, type]:
            return plugins if kind == "force_law" else {}

        @granflow.hookimpl
        def granflow_integrators(self) -> dict[str, type]:
            return plugins if kind == "integrator" else {}

        @granflow.hookimpl
        def granflow_lammps_mappings(self) -> dict[type, Callable[..., Any]]:
            return mappings or {}

    manager = granflow.PluginManager()
    manager.register(Provider(), name="user-plugins")
    return manager


def without(forces: dict, name: str) -> dict:
    """The pinned scene's force tables with ``name`` left out."""
    return {k: v for k, v in forces.items() if k != name}


def test_a_subclass_of_hertz_exports_as_hertz(tmp_path):
    class SofterHertz(Hertz):
        """A user's Hertz law, for instance with its own diagnostics."""

    base = pinned_scene()
    forces = base.table("forces")
    user = {"softer_hertz": forces["hertz"], **without(forces, "hertz")}
    manager = manager_with("force_law", {"softer_hertz": SofterHertz})
    sim = Exportable.build(base.with_overrides(forces=user), plugins=manager)
    assert type(sim.force_laws[0]) is SofterHertz
    assert exported(sim, tmp_path / "user") == exported(
        Exportable.build(base), tmp_path / "builtin"
    )


class Spring(granflow.ForceLaw):
    def __init__(self, k: float) -> None:
        self.k = k

    def add_forces(self, contacts) -> None:
        contacts.fn += self.k * contacts.xi


def test_a_user_law_exports_through_its_mapping(tmp_path):
    def spring(law: Spring) -> LammpsContact:
        return LammpsContact(normal=NormalModel("hooke", law.k, "k"))

    manager = manager_with("force_law", {"spring": Spring}, {Spring: spring})
    user = Exportable.build(pinned_scene(forces={"spring": {"k": 5000.0}}), plugins=manager)
    builtin = Exportable.build(pinned_scene(forces={"hooke": {"k": 5000.0}}))
    assert exported(user, tmp_path / "user") == exported(builtin, tmp_path / "builtin")


class Unmapped(granflow.ForceLaw):
    def __init__(self, sticky: bool = True) -> None:
        self.sticky = sticky

    def add_forces(self, contacts) -> None:
        pass


def says_wrong_type(law: Unmapped) -> object:
    return "hertz"


def says_not_this(law: Unmapped) -> LammpsContact:
    raise NotExpressible("sticky", law.sticky, "attraction has no LAMMPS sub-model")


@pytest.mark.parametrize(
    ("mapping", "field", "reason"),
    [
        (None, "forces.user", "has no LAMMPS equivalent: no LAMMPS mapping"),
        (says_wrong_type, "forces.user", "its LAMMPS mapping gave a str, not LammpsContact"),
        (says_not_this, "forces.user.sticky", "attraction has no LAMMPS sub-model"),
    ],
)
def test_a_law_that_cannot_be_expressed_is_refused_in_one_line(tmp_path, mapping, field, reason):
    mappings = {Unmapped: mapping} if mapping else None
    manager = manager_with("force_law", {"user": Unmapped}, mappings)
    sim = Exportable.build(pinned_scene(**{"forces.user": {}}), plugins=manager)
    with pytest.raises(SceneError) as err:
        write_lammps(sim, tmp_path)
    message = str(err.value)
    assert err.value.field == field
    assert message.startswith(f"{field} = ")
    assert "test_export_lammps_plugins.Unmapped" in message and reason in message
    assert "\n" not in message
    assert not list(tmp_path.iterdir())


def test_the_outlet_gate_is_refused_naming_its_parameter(tmp_path):
    scene = granflow.load_scene("small_hopper", ["sources.outlet.opens_at=0.01"])
    with pytest.raises(SceneError) as err:
        write_lammps(Exportable.build(scene), tmp_path)
    assert err.value.field == "sources.outlet.opens_at"
    assert "granflow_builtins.sources.Outlet: the gate is a line wall" in str(err.value)


def test_an_integrator_names_its_fix(tmp_path):
    class LimitedVerlet(VelocityVerlet):
        """Mapped on its own: its mapping is found before the one of its base class."""

    manager = manager_with(
        "integrator", {"limited_verlet": LimitedVerlet}, {LimitedVerlet: lambda _: "nve/limit 0.1"}
    )
    sim = Exportable.build(pinned_scene(**{"integrator.name": "limited_verlet"}), plugins=manager)
    script = write_lammps(sim, tmp_path).read_text()
    assert "\nfix integrate free nve/limit 0.1\n" in script


def test_a_class_mapped_twice_is_refused_naming_both(tmp_path):
    manager = manager_with("force_law", {}, {Hertz: lambda law: LammpsContact()})
    with pytest.raises(PluginError) as err:
        write_lammps(Exportable.build(pinned_scene(), plugins=manager), tmp_path)
    assert str(err.value) == (
        "the LAMMPS mapping of granflow_builtins.forces.Hertz is provided by both "
        "builtins = granflow_builtins and user-plugins"
    )


def test_two_laws_filling_one_sub_model_are_refused(tmp_path):
    scene = pinned_scene(**{"forces.second_dashpot": {"gamma": 10.0}})
    manager = manager_with("force_law", {"second_dashpot": NormalDashpot})
    sim = Exportable.build(scene, plugins=manager)
    with pytest.raises(SceneError, match=r"one normal damping per pair \(forces.normal_dashpot"):
        write_lammps(sim, tmp_path)


def test_the_core_names_no_builtin_plugin():
    named = [
        str(path.relative_to(CORE))
        for path in CORE.rglob("*.py")
        if "granflow_builtins" in path.read_text()
    ]
    assert named == []


PHYSICS_ONLY = """
import pkgutil, sys
import granflow, granflow_builtins
for module in pkgutil.iter_modules(granflow_builtins.__path__):
    if module.name != "lammps":
        __import__(f"granflow_builtins.{module.name}")
for name, overrides in [
    ("small_hopper", ["scene.steps=20"]),
    ("fig3", ["scene.steps=200", "sources.outlet.opens_at=0.01"]),
    ("slope", ["scene.steps=20"]),
]:
    granflow.Simulation(granflow.load_scene(name, overrides)).run()
print(sorted(m for m in sys.modules if m.startswith("granflow.export")))
print("granflow_builtins.lammps" in sys.modules)
from granflow.export import Exportable, write_lammps
write_lammps(Exportable.build(granflow.load_scene("small_hopper")), sys.argv[1])
print("granflow_builtins.lammps" in sys.modules)
"""


def test_no_physics_plugin_imports_the_exporter(tmp_path):
    """Every module of the built-ins but their LAMMPS mappings, and runs of scenes with every
    built-in kind of plugin, leave granflow.export unimported; the exporter's hook brings the
    mappings in."""
    result = subprocess.run(
        [sys.executable, "-c", PHYSICS_ONLY, str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == ["[]", "False", "True"]
