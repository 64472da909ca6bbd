"""Scene loading, overrides and the validation that names the offending field."""

from __future__ import annotations

import pytest

import granflow
from granflow.errors import SceneError
from granflow.scene import Scene, builtin_scene_names
from granflow.scene_text import apply_override, parse_override, parse_toml, to_toml


def test_builtin_scenes_all_load_and_validate() -> None:
    names = builtin_scene_names()
    builtins = {"fig1", "fig2", "fig3", "fig4", "small_hopper", "two_discs", "slope"}
    assert builtins | {"fig1_10k", "pile_100k"} <= set(names)
    for name in names:
        scene = granflow.load_scene(name)
        assert scene.name == name
        assert scene.dt > 0 and scene.steps > 0


def test_fig_scenes_carry_the_paper_captions() -> None:
    fig1 = granflow.load_scene("fig1").data
    assert fig1["hopper"] == {"theta": 30.0, "outlet": 8.0, "height": 150.0}
    assert fig1["forces"]["normal_dashpot"]["gamma"] == 500.0
    assert fig1["forces"]["viscous_shear"]["gamma_s"] == 100.0
    assert fig1["forces"]["cundall"] == {"k_s": 1000.0, "mu": 0.5}
    fig2 = granflow.load_scene("fig2").data
    assert (fig2["hopper"]["theta"], fig2["hopper"]["outlet"]) == (10.0, 10.0)
    assert fig2["forces"]["normal_dashpot"]["gamma"] == 100.0
    assert fig2["forces"]["viscous_shear"]["gamma_s"] == 500.0
    fig3 = granflow.load_scene("fig3").data
    assert "refill" in fig3["sources"]
    fig4 = granflow.load_scene("fig4").data
    assert (fig4["hopper"]["theta"], fig4["hopper"]["outlet"]) == (150.0, 10.0)
    assert "viscous_shear" not in fig4["forces"]  # gamma_s = 0


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("hopper.theta=10", ("hopper.theta", 10)),
        ("forces.cundall.mu=0.0", ("forces.cundall.mu", 0.0)),
        ("walls.model=line_wall", ("walls.model", "line_wall")),
        ("walls.diameters=[0.5]", ("walls.diameters", [0.5])),
        ("walls.friction=false", ("walls.friction", False)),
    ],
)
def test_parse_override(text: str, expected: tuple) -> None:
    assert parse_override(text) == expected


def test_override_changes_the_scene() -> None:
    scene = granflow.load_scene("fig1", ["hopper.theta=10", "forces.cundall.mu=0"])
    assert scene.data["hopper"]["theta"] == 10
    assert scene.data["forces"]["cundall"]["mu"] == 0
    again = scene.with_overrides(**{"scene.seed": 5})
    assert again.seed == 5 and scene.seed == 1


def test_override_through_a_value_is_refused() -> None:
    data = {"hopper": {"theta": 3.0}}
    with pytest.raises(SceneError, match="hopper.theta"):
        apply_override(data, "hopper.theta.x", 1)


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("scene.dt=0", "scene.dt"),
        ("scene.dt=-1e-4", "scene.dt"),
        ("scene.steps=0", "scene.steps"),
        ("scene.steps=1.5", "scene.steps"),
        ("hopper.theta=0", "hopper.theta"),
        ("hopper.theta=180", "hopper.theta"),
        ("hopper.outlet=0.5", "hopper.outlet"),
        ('scene.units="furlongs"', "scene.units"),
        ("particles.width=0.9", "particles.width"),
        ("hopper.thetaa=3", "hopper.thetaa"),
        ("bogus.key=1", "bogus"),
        ('scene.dt="fast"', "scene.dt"),
    ],
)
def test_bad_values_name_field_and_value(override: str, field: str) -> None:
    with pytest.raises(SceneError) as info:
        granflow.load_scene("small_hopper", [override])
    assert info.value.field == field
    assert field in str(info.value)


def test_plugin_parameter_errors_name_the_field() -> None:
    scene = granflow.load_scene("small_hopper", ["forces.cundall.mu=-0.1"])
    with pytest.raises(SceneError) as info:
        granflow.Simulation(scene)
    assert info.value.field == "forces.cundall.mu" and info.value.value == -0.1
    scene = granflow.load_scene("small_hopper", ["forces.hertz.YY=3"])
    with pytest.raises(SceneError, match="forces.hertz.YY"):
        granflow.Simulation(scene)
    scene = granflow.load_scene("small_hopper", ["forces.hertzz.Y=3"])
    with pytest.raises(SceneError, match="unknown force law"):
        granflow.Simulation(scene)


def test_toml_syntax_error_names_the_line(tmp_path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("[scene]\ndt = 1e-4\nsteps = = 3\n")
    with pytest.raises(SceneError, match="line 3"):
        granflow.load_scene(str(path))


def test_unknown_scene_lists_the_builtins() -> None:
    with pytest.raises(SceneError, match="fig1"):
        granflow.load_scene("no_such_scene")


def test_particles_that_do_not_fit_are_refused() -> None:
    scene = granflow.load_scene("small_hopper", ["particles.count=5000"])
    with pytest.raises(SceneError, match="particles.count"):
        granflow.Simulation(scene)


def test_coincident_particles_are_refused() -> None:
    scene = granflow.Scene(
        {
            "scene": {"dt": 1e-4, "steps": 10, "gravity": 0.0},
            "particles": {"positions": [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]},
            "forces": {"hertz": {"Y": 1e6}},
        }
    )
    with pytest.raises(SceneError, match="particles 0 and 2"):
        granflow.Simulation(scene)


def test_the_skin_defaults_to_a_fifth_of_d0() -> None:
    scene = granflow.load_scene("two_discs", ["particles.diameter=0.001"])
    assert scene.table("neighbours")["skin"] == pytest.approx(2e-4)
    assert granflow.load_scene("fig1").table("neighbours")["skin"] == pytest.approx(0.2)


def _segment_scene(segments: object) -> dict:
    return {
        "scene": {"dt": 1e-4, "steps": 10},
        "walls": {"model": "line_wall", "segments": segments},
        "particles": {"positions": [[0.0, 1.0]]},
        "forces": {"hertz": {"Y": 1e6}},
    }


@pytest.mark.parametrize(
    ("segments", "field", "reason"),
    [
        ([{"a": [float("nan"), 0.0], "b": [1.0, 0.0]}], "walls.segments[0].a[0]", "finite"),
        (
            [{"a": [0.0, 0.0], "b": [1.0, 0.0]}, {"a": [1.0], "b": [2.0, 0.0]}],
            "walls.segments[1].a",
            "2 entries",
        ),
        ([{"a": "0, 0", "b": [1.0, 0.0]}], "walls.segments[0].a", "list"),
        ([{"a": [0.0, 0.0], "b": [1.0, "x"]}], "walls.segments[0].b[1]", "number"),
        ([5], "walls.segments[0]", "table"),
        (5, "walls.segments", "list"),
        ([{"a": [0.0, 0.0]}], "walls.segments[0].b", "missing"),
        (
            [{"a": [0.0, 0.0], "b": [1.0, 0.0], "sides": [0.0, 1.0]}],
            "walls.segments[0].sides",
            "unknown key",
        ),
        (
            [{"a": [0.0, 0.0], "b": [1.0, 0.0], "side": [0.0, 0.0]}],
            "walls.segments[0].side",
            "unit",
        ),
        ([{"a": [1.0, 1.0], "b": [1.0, 1.0]}], "walls.segments[0]", "coincide"),
    ],
)
def test_wall_segments_are_declared_like_every_other_key(
    segments: object, field: str, reason: str
) -> None:
    """A segment's coordinates are converted and checked when the scene is read, and the
    error names the segment, its key and the entry."""
    with pytest.raises(SceneError, match=reason) as caught:
        granflow.Scene(_segment_scene(segments))
    assert caught.value.field == field


def test_wall_segments_convert_to_floats() -> None:
    scene = granflow.Scene(_segment_scene([{"a": [0, 0], "b": [2, 0], "tag": "floor"}]))
    assert scene.to_dict()["walls"]["segments"] == [
        {"a": [0.0, 0.0], "b": [2.0, 0.0], "tag": "floor"}
    ]


def test_a_scene_is_read_only_after_validation() -> None:
    """A validated scene changes only through with_overrides / without, which make new ones:
    nothing that reads a scene can change it under another reader."""
    scene = granflow.load_scene("fig1")
    for change in (
        lambda: scene.data.__setitem__("hopper", {}),
        lambda: scene.table("forces")["cundall"].update(mu=0.0),
        lambda: scene.table("scene").pop("dt"),
        lambda: scene.table("observers").setdefault("clogs", {}),
    ):
        with pytest.raises(TypeError, match="read-only"):
            change()
    with pytest.raises(AttributeError):
        scene.table("walls")["diameters"].append(1.0)  # lists are tuples
    with pytest.raises(AttributeError):
        scene.dt = 1e-4
    changed = scene.with_overrides(**{"forces.cundall.mu": 0.0}).without("observers")
    assert changed.table("forces")["cundall"]["mu"] == 0.0 and "observers" not in changed.data
    assert scene.table("forces")["cundall"]["mu"] == 0.5 and "observers" in scene.data
    assert changed != scene and scene == granflow.load_scene("fig1")


def test_a_scene_travels_as_plain_data() -> None:
    import json
    import pickle

    scene = granflow.load_scene("slope")
    plain = scene.to_dict()
    plain["walls"]["segments"][0]["a"][0] = 0.0  # the caller's copy
    assert scene.table("walls")["segments"][0]["a"][0] == -100.0
    assert type(pickle.loads(pickle.dumps(scene.data))) is dict
    assert json.loads(json.dumps(scene.data)) == scene.to_dict()
    assert granflow.Scene(json.loads(json.dumps(scene.data))) == scene


@pytest.mark.parametrize("name", builtin_scene_names())
def test_a_scene_written_as_toml_reads_back_the_same(name: str) -> None:
    """``to_toml`` (a tuned scene written out, ``granflow tune --write``) loses nothing."""
    scene = granflow.load_scene(name)
    assert Scene(parse_toml(to_toml(scene.to_dict()), name)) == scene
