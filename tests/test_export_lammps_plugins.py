"""Plugins say what they are in LAMMPS: a user's subclass of a built-in exports as the
built-in does, a user's own law exports through its ``lammps`` method, and what cannot be
expressed is refused in one line naming the scene field and the plugin's class."""

from __future__ import annotations

from pathlib import Path

import pytest
from granflow_builtins.forces import Hertz, NormalDashpot
from granflow_builtins.integrators import VelocityVerlet
from test_export_lammps_pinned import exported, pinned_scene

import granflow
from granflow.errors import SceneError
from granflow.export import Exportable, write_lammps
from granflow.export.lammps_model import LammpsContact, NormalModel, NotExpressible

CORE = Path(granflow.__file__).parent


def manager_with(kind: str, plugins: dict[str, type]) -> granflow.PluginManager:
    """The default plugins plus ``plugins``, registered as a user's package would."""

    class Provider:
        @granflow.hookimpl
        def granflow_force_laws(self) -> dict[str, type]:
            return plugins if kind == "force_law" else {}

        @granflow.hookimpl
        def granflow_integrators(self) -> dict[str, type]:
            return plugins if kind == "integrator" else {}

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


def test_a_user_law_exports_through_its_lammps_method(tmp_path):
    class Spring(granflow.ForceLaw):
        def __init__(self, k: float) -> None:
            self.k = k

        def add_forces(self, contacts) -> None:
            contacts.fn += self.k * contacts.xi

        def lammps(self) -> LammpsContact:
            return LammpsContact(normal=NormalModel("hooke", self.k, "k"))

    manager = manager_with("force_law", {"spring": Spring})
    user = Exportable.build(pinned_scene(forces={"spring": {"k": 5000.0}}), plugins=manager)
    builtin = Exportable.build(pinned_scene(forces={"hooke": {"k": 5000.0}}))
    assert exported(user, tmp_path / "user") == exported(builtin, tmp_path / "builtin")


class NoMethod:
    """A force law that does not subclass ``ForceLaw``: no ``lammps`` method at all."""

    phase = "normal"
    history = ()

    def add_forces(self, contacts) -> None:
        pass

    def collision_scales(self, m_eff: float, speed: float) -> None:
        return None

    def damping_rate(self) -> float:
        return 0.0


class SaysNone(granflow.ForceLaw):
    def add_forces(self, contacts) -> None:
        pass


class SaysWrongType(SaysNone):
    def lammps(self) -> object:
        return "hertz"


class SaysNotThis(SaysNone):
    def __init__(self, sticky: bool = True) -> None:
        self.sticky = sticky

    def lammps(self) -> LammpsContact:
        raise NotExpressible("sticky", self.sticky, "attraction has no LAMMPS sub-model")


@pytest.mark.parametrize(
    ("cls", "field", "reason"),
    [
        (NoMethod, "forces.user", "has no LAMMPS equivalent: no lammps() method"),
        (SaysNone, "forces.user", "has no LAMMPS equivalent: its lammps() returns None"),
        (SaysWrongType, "forces.user", "lammps() gave a str, not LammpsContact"),
        (SaysNotThis, "forces.user.sticky", "attraction has no LAMMPS sub-model"),
    ],
)
def test_a_law_that_cannot_say_is_refused_in_one_line(tmp_path, cls, field, reason):
    manager = manager_with("force_law", {"user": cls})
    sim = Exportable.build(pinned_scene(**{"forces.user": {}}), plugins=manager)
    with pytest.raises(SceneError) as err:
        write_lammps(sim, tmp_path)
    message = str(err.value)
    assert err.value.field == field
    assert f"{cls.__module__}.{cls.__qualname__}" in message and reason in message
    assert "\n" not in message
    assert not list(tmp_path.iterdir())


def test_an_integrator_names_its_fix(tmp_path):
    class LimitedVerlet(VelocityVerlet):
        def lammps(self) -> str:
            return "nve/limit 0.1"

    manager = manager_with("integrator", {"limited_verlet": LimitedVerlet})
    sim = Exportable.build(pinned_scene(**{"integrator.name": "limited_verlet"}), plugins=manager)
    script = write_lammps(sim, tmp_path).read_text()
    assert "\nfix integrate free nve/limit 0.1\n" in script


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
