"""Plugin discovery through entry points, registries and misuse."""

from __future__ import annotations

import abc
import textwrap
from pathlib import Path

import numpy as np
import pytest
from granflow_builtins.forces import Hooke

import granflow
import granflow.cli
from granflow.errors import PluginError
from granflow.plugins import KINDS, PLUGIN_SECTIONS, PluginManager
from granflow.study.plan import check_plugins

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


HOOKS = (
    "granflow_closed_forms, granflow_controllers, granflow_force_laws, granflow_force_models, "
    "granflow_integrators, granflow_lammps_mappings, granflow_observers, granflow_recorders, "
    "granflow_sources, granflow_wall_models"
)


@pytest.mark.parametrize("optional", [False, True])
def test_a_misspelled_hook_is_caught_at_registration(optional: bool) -> None:
    """Even one marked optional: granflow's specs are all in one module, so a hook without a
    spec is a misspelling."""

    class Typo:
        @granflow.hookimpl(optionalhook=optional)
        def granflow_force_lawz(self) -> dict:
            return {}

    manager = PluginManager()
    with pytest.raises(PluginError) as err:
        manager.register(Typo(), name="typo")
    assert (
        str(err.value)
        == f"plugin typo: granflow_force_lawz: no such granflow hook (the hooks: {HOOKS})"
    )
    assert "typo" not in dict(manager.pm.list_name_plugin())


def test_every_hook_granflow_calls_has_a_spec() -> None:
    hooks = PluginManager().hook
    assert all(getattr(hooks, kind.hook).has_spec() for kind in KINDS.values())


def test_an_argument_the_spec_lacks_is_refused_at_registration() -> None:
    class TakesTheScene:
        @granflow.hookimpl
        def granflow_force_laws(self, scene) -> dict:  # noqa: ANN001
            return {}

    manager = PluginManager()
    with pytest.raises(PluginError) as err:
        manager.register(TakesTheScene(), name="takes-the-scene")
    message = str(err.value)
    assert message.startswith("plugin takes-the-scene: hook 'granflow_force_laws'")
    assert "{'scene'} are declared in the hookimpl but can not be found in the hookspec" in message
    assert "\n" not in message
    assert "takes-the-scene" not in dict(manager.pm.list_name_plugin())


def test_a_hook_function_not_marked_as_one_is_refused() -> None:
    """pluggy passes over a function without the marker: the plugin would lose it silently."""

    class Unmarked:
        @granflow.hookimpl
        def granflow_sources(self) -> dict:
            return {}

        def granflow_force_laws(self) -> dict:
            return {"stiction": Hooke}

    with pytest.raises(PluginError) as err:
        PluginManager().register(Unmarked())
    assert str(err.value) == "plugin Unmarked: granflow_force_laws: not marked @granflow.hookimpl"


def test_an_entry_point_whose_hook_takes_an_argument_is_broken(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    source = PLUGIN_SOURCE.replace("def granflow_force_laws():", "def granflow_force_laws(dt):")
    install_fake_distribution(tmp_path, "gf_takes_dt", source)
    monkeypatch.syspath_prepend(str(tmp_path))
    manager = PluginManager()
    (problem,) = manager.broken.values()
    assert problem.startswith("hook 'granflow_force_laws'; hookimpl definition:")
    assert "{'dt'} are declared in the hookimpl but can not be found in the hookspec" in problem
    assert "stiction" not in manager.registry("force_law")


def test_a_name_provided_twice_is_refused() -> None:
    class Again:
        @granflow.hookimpl
        def granflow_force_laws(self) -> dict:
            return {"hertz": Hooke}

    manager = PluginManager()
    manager.register(Again(), name="again")
    with pytest.raises(PluginError) as err:
        manager.registry("force_law")
    # in registration order, as granflow.hookspec says: the entry points, then by hand
    assert str(err.value) == (
        "force_law 'hertz' is provided by both builtins = granflow_builtins and again"
    )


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
            return {"fine": Hooke}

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
            return {"stiction": Hooke}

    manager.register(Again(), name="again")
    with pytest.raises(PluginError, match="stiction") as twice:
        manager.registry("force_law")
    assert winner in str(twice.value) and refused not in str(twice.value)


@pytest.mark.parametrize("kind", [kind for kind, spec in KINDS.items() if spec.section])
def test_every_kind_a_scene_names_is_read_from_the_one_table(kind: str) -> None:
    """The scene and a study's plan know a kind's section from ``KINDS`` alone: a table of
    an unknown plugin of that kind is refused before any run, naming its field."""
    spec = KINDS[kind]
    if spec.key is None:
        field, override = f"{spec.section}.nowhere", {f"{spec.section}.nowhere": {}}
    else:
        field, override = spec.section, {f"{spec.section}.{spec.key}": "nowhere"}
    scene = granflow.load_scene("two_discs").with_overrides(**override)
    with pytest.raises(granflow.SceneError) as err:
        check_plugins(scene, PluginManager(), set())
    assert err.value.field == field
    assert err.value.reason.startswith(f"unknown {kind.replace('_', ' ')} (known: ")


@pytest.mark.parametrize("section", PLUGIN_SECTIONS)
def test_a_plugin_section_holds_tables(section: str) -> None:
    with pytest.raises(granflow.SceneError) as err:
        granflow.load_scene("two_discs", [f"{section}.x=1"])
    assert err.value.field == f"{section}.x"


@pytest.mark.parametrize(
    ("base", "required"),
    [
        (granflow.ForceLaw, {"add_forces"}),
        (granflow.WallModel, {"build"}),
        (granflow.Integrator, {"before_forces", "after_forces"}),
        (granflow.Source, {"apply"}),
        (granflow.Observer, set()),  # every callback of an observer is optional
    ],
)
def test_the_base_classes_are_abstract_in_what_a_plugin_must_implement(
    base: type, required: set[str]
) -> None:
    assert issubclass(base, abc.ABC)
    assert base.__abstractmethods__ == required
    incomplete = type("Incomplete", (base,), {})
    if required:
        with pytest.raises(TypeError, match="abstract"):
            incomplete()
    else:
        incomplete()


class NotALaw:
    """Has a force law's methods, but is no ``granflow.ForceLaw``."""

    phase = "normal"
    history = ()
    passive = True

    def add_forces(self, contacts: granflow.ContactBatch) -> None:
        pass


class ProvidesNotALaw:
    @granflow.hookimpl
    def granflow_force_laws(self) -> dict:
        return {"hooke_too": Hooke, "not_a_law": NotALaw}


def test_a_class_that_does_not_subclass_its_base_is_refused_at_registration() -> None:
    manager = PluginManager()
    with pytest.raises(PluginError) as err:
        manager.register(ProvidesNotALaw(), name="odd")
    message = str(err.value)
    assert message == (
        "plugin odd: force_law 'not_a_law' = test_plugins.NotALaw is not a subclass of "
        "granflow.ForceLaw"
    )
    assert "hooke_too" not in manager.registry("force_law")  # nothing of it is left behind


NOT_A_LAW_SOURCE = """
import granflow

class NotALaw:
    def add_forces(self, contacts):
        pass

@granflow.hookimpl
def granflow_force_laws():
    return {"not_a_law": NotALaw}
"""


def test_an_entry_point_with_such_a_class_is_broken_warned_of_and_named_by_a_scene(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    install_fake_distribution(tmp_path, "gf_not_a_law", NOT_A_LAW_SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    manager = PluginManager()
    reason = "force_law 'not_a_law' = gf_not_a_law.NotALaw is not a subclass of granflow.ForceLaw"
    assert manager.broken == {"gf_not_a_law = gf_not_a_law": reason}
    scene = granflow.load_scene("two_discs", ["forces.not_a_law.k=1"])
    with pytest.raises(granflow.SceneError) as err:
        granflow.Simulation(scene, plugins=manager)
    assert err.value.field == "forces.not_a_law"
    assert f"gf_not_a_law = gf_not_a_law ({reason})" in str(err.value)
    monkeypatch.setattr(granflow.plugins, "default_manager", lambda: manager)
    import granflow.cli.plugins as plugins_command  # the command's module, as main loads it

    monkeypatch.setattr(plugins_command, "default_manager", lambda: manager)
    assert granflow.cli.main(["plugins"]) == 0
    (warning,) = capsys.readouterr().err.splitlines()
    assert warning == f"granflow: warning: plugin gf_not_a_law = gf_not_a_law: {reason}"


class RefersToNotALaw:
    @granflow.hookimpl
    def granflow_force_laws(self) -> dict:
        return {"not_a_law": "test_plugins:NotALaw", "hooke_ref": "granflow_builtins.forces:Hooke"}


def test_a_reference_to_such_a_class_is_refused_when_a_scene_asks_for_it() -> None:
    manager = PluginManager()
    manager.register(RefersToNotALaw(), name="refs")
    registry = manager.registry("force_law")
    assert "not_a_law" in registry and "not_a_law" not in registry.loadable()
    assert registry["hooke_ref"] is Hooke
    reason = "force_law 'not_a_law' = test_plugins.NotALaw is not a subclass of granflow.ForceLaw"
    assert manager.broken == {"refs": reason}
    scene = granflow.load_scene("two_discs", ["forces.not_a_law.k=1"])
    with pytest.raises(granflow.SceneError) as err:
        granflow.Simulation(scene, plugins=manager)
    assert err.value.field == "forces.not_a_law"
    assert err.value.reason == f"plugin refs: {reason}"


class HalfALaw(granflow.ForceLaw):
    """A force law without ``add_forces``."""


class ProvidesHalfALaw:
    @granflow.hookimpl
    def granflow_force_laws(self) -> dict:
        return {"half": HalfALaw}


def test_a_class_that_leaves_out_what_it_must_implement_is_refused_at_registration() -> None:
    with pytest.raises(PluginError) as err:
        PluginManager().register(ProvidesHalfALaw())
    assert str(err.value) == (
        "plugin ProvidesHalfALaw: force_law 'half' = test_plugins.HalfALaw does not implement "
        "add_forces (abstract in granflow.ForceLaw)"
    )
