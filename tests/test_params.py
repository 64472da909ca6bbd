"""Parameters declared as data: every value typed, every refusal naming its field."""

from __future__ import annotations

import pytest
from granflow_builtins.forces import Hertz, NormalDashpot

import granflow
from granflow.errors import SceneError
from granflow.params import (
    Param,
    array_of,
    boolean,
    declare,
    integer,
    one_of,
    parameters_of,
    positive_real,
    real_in,
)


def _sim(*overrides: str) -> granflow.Simulation:
    scene = granflow.load_scene("small_hopper", ["particles.count=20", *overrides])
    return granflow.Simulation(scene)


@pytest.mark.parametrize("word", ["False", "false", "FALSE", '"false"', '"False"'])
def test_friction_false_in_any_case_switches_wall_friction_off(word: str) -> None:
    assert not _sim(f"walls.friction={word}").system.walls.disc_friction.any()


@pytest.mark.parametrize("word", ["True", "true", '"TRUE"'])
def test_friction_true_in_any_case_keeps_it_on(word: str) -> None:
    assert _sim(f"walls.friction={word}").system.walls.disc_friction.all()


@pytest.mark.parametrize("word", ["no", "maybe", "0", "1", "[]", '""'])
def test_anything_else_is_refused_naming_the_field(word: str) -> None:
    with pytest.raises(SceneError) as caught:
        _sim(f"walls.friction={word}")
    assert caught.value.field == "walls.friction"


@pytest.mark.parametrize("word", ["False", '"false"'])
def test_dashpot_clip_false_is_false(word: str) -> None:
    laws = _sim(f"forces.normal_dashpot.clip={word}").engine.force_laws
    dashpot = next(law for law in laws if isinstance(law, NormalDashpot))
    assert dashpot.clip is False and dashpot.phase == "normal"


@pytest.mark.parametrize("value", ["abc", "true", "-1", "0", "nan", "[1.0]"])
def test_a_bad_number_names_its_field(value: str) -> None:
    with pytest.raises(SceneError) as caught:
        _sim(f"forces.hertz.Y={value}")
    assert caught.value.field == "forces.hertz.Y"


def test_unknown_keys_list_the_valid_ones() -> None:
    with pytest.raises(SceneError, match="valid: Y") as caught:
        _sim("forces.hertz.young=1e6")
    assert caught.value.field == "forces.hertz.young"
    with pytest.raises(SceneError, match="valid: theta, outlet, height"):
        _sim("hopper.angle=30.0")
    with pytest.raises(SceneError, match="valid: .*count.*width"):
        _sim("particles.colour=1")


def test_a_missing_required_parameter_is_named() -> None:
    with pytest.raises(SceneError) as caught:
        _sim("forces.cundall={ k_s = 1000.0 }")
    assert caught.value.field == "forces.cundall.mu" and caught.value.reason == "missing"


def test_core_values_are_converted() -> None:
    scene = granflow.load_scene("small_hopper", ["scene.steps=1e3", "particles.count=20"])
    assert scene.steps == 1000 and isinstance(scene.steps, int)
    with pytest.raises(SceneError, match="scene.steps"):
        granflow.load_scene("small_hopper", ["scene.steps=10.5"])
    with pytest.raises(SceneError, match="stability.preflight"):
        granflow.load_scene("small_hopper", ['stability.preflight="maybe"'])


def test_direct_construction_is_checked_too() -> None:
    with pytest.raises(SceneError) as caught:
        Hertz(Y="abc")
    assert caught.value.field == "Y"
    assert NormalDashpot(gamma=1.0, clip="False").clip is False


def test_converters() -> None:
    assert boolean("TrUe") is True and boolean(False) is False
    for bad in (0, 1, "yes", None):
        with pytest.raises(ValueError):
            boolean(bad)
    assert positive_real(3) == 3.0
    for bad in (0, -1, True, "1", float("inf")):
        with pytest.raises(ValueError):
            positive_real(bad)
    assert real_in(0, 1)(1) == 1.0
    with pytest.raises(ValueError, match=r"\(0, 1\]"):
        real_in(0, 1, low_open=True)(0)
    assert integer(low=1)(2.0) == 2
    with pytest.raises(ValueError):
        integer(low=1)(0)
    assert one_of("a", "b")("a") == "a"
    with pytest.raises(ValueError, match="'a', 'b'"):
        one_of("a", "b")("c")
    assert array_of(positive_real, length=2)([1, 2]) == [1.0, 2.0]
    with pytest.raises(ValueError, match=r"\[1\] = -2: must be a real > 0"):
        array_of(positive_real)([1, -2])


def test_declare_needs_every_parameter_and_documents_them() -> None:
    with pytest.raises(TypeError, match="declare exactly"):

        class Half:
            @declare(a=Param(positive_real, "a"))
            def __init__(self, a: float, b: float = 1.0) -> None:
                pass

    declared = parameters_of(NormalDashpot)
    assert declared is not None and list(declared) == ["gamma", "clip"]
    assert declared["clip"].default is False
    assert "boolean" in declared["clip"].describe("clip")
    assert declared["gamma"].describe("gamma").startswith("gamma [1/s]: real >= 0, required.")


def test_every_builtin_plugin_declares_its_parameters() -> None:
    manager = granflow.PluginManager()
    for kind in ("force_law", "wall_model", "source", "observer"):
        for name, cls in manager.registry(kind).items():
            assert parameters_of(cls) is not None, f"{kind} {name} declares no parameters"
