"""``granflow compare``'s pieces: the Pareto front, the closed forms, the errors, the models
and the grid, and its refusals (one line, exit 2, nothing written)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from granflow.cli import main
from granflow.compare import ClosedForm, pareto_front, resolve
from granflow.compare.cases import QUANTITIES, collision
from granflow.compare.closed_form import closed_form
from granflow.compare.plan import REFINE
from granflow.compare.report import front_table, write_outputs
from granflow.compare.results import closed_value, error, rows
from granflow.compare.run import plan
from granflow.errors import SceneError
from granflow.plugins import default_manager

PLUGINS = default_manager()


def test_the_front_of_hand_made_points() -> None:
    cost = [1.0, 2.0, 3.0, 4.0, math.nan, 5.0, 2.0]
    err = [5.0, 3.0, 4.0, 1.0, 0.0, 1.0, 3.0]
    # (3, 4) is beaten by (2, 3); (5, 1) by (4, 1); NaN is never on it; the tie (2, 3) twice
    # is on it twice, as neither beats the other
    assert pareto_front(cost, err).tolist() == [True, True, False, True, False, False, True]


def test_a_nan_dominates_nothing_and_one_point_is_its_own_front() -> None:
    assert pareto_front([1.0, 2.0], [math.inf, 1.0]).tolist() == [False, True]
    assert pareto_front([3.0], [0.5]).tolist() == [True]
    assert pareto_front([], []).tolist() == []


def laws(*names: str) -> list:
    return resolve(names[0], PLUGINS).force_laws(PLUGINS)


def test_the_closed_forms_of_the_builtin_laws() -> None:
    hooke = closed_form(PLUGINS, laws("hooke"), 0.5, 20.0)
    assert hooke is not None and hooke.restitution == 1.0 and hooke.conserves_energy
    assert hooke.contact_time == pytest.approx(math.pi * math.sqrt(0.5 / 2e5), rel=1e-12)
    damped = closed_form(PLUGINS, laws("hooke+dashpot"), 0.5, 20.0)
    omega = math.sqrt(2e5 / 0.5 - 250.0**2)
    assert damped is not None and not damped.conserves_energy
    assert damped.contact_time == pytest.approx(math.pi / omega, rel=1e-12)
    assert damped.restitution == pytest.approx(math.exp(-250.0 * math.pi / omega), rel=1e-12)
    hertz = closed_form(PLUGINS, laws("hertz"), 0.5, 1.0)
    assert hertz is not None and hertz.restitution == 1.0
    assert hertz.contact_time / (0.5 / 1e6) ** 0.4 == pytest.approx(3.21807, abs=1e-5)
    assert closed_form(PLUGINS, laws("paper"), 0.5, 20.0) is None  # Hertz with a dashpot


def test_a_clipped_dashpot_has_no_closed_form(tmp_path: Path) -> None:
    path = tmp_path / "clipped.toml"
    path.write_text(
        "[forces.hooke]\nk = 2e5\n[forces.normal_dashpot]\ngamma = 500.0\nclip = true\n"
    )
    assert closed_form(PLUGINS, resolve(str(path), PLUGINS).force_laws(PLUGINS), 0.5, 20.0) is None


def simulated(model: str, steps_per_collision: float) -> tuple[ClosedForm, dict[str, float]]:
    """The closed form of ``model``'s collision and what the collision case measures with
    velocity Verlet at ``steps_per_collision``."""
    laws = resolve(model, PLUGINS)
    exact = closed_form(PLUGINS, laws.force_laws(PLUGINS), 0.5, 20.0)
    assert exact is not None
    dt = exact.contact_time / steps_per_collision
    result = collision(laws.tables("velocity_verlet", "float64"), dt, {})
    assert result["status"] == "ok" and result["cost"] > 0
    return exact, result["values"]


def closed_errors(exact: ClosedForm, values: dict[str, float]) -> list[float]:
    return [error(values[q], closed_value(exact, q), q) for q in ("contact_time", "restitution")]


def test_the_simulated_collision_meets_the_closed_form_of_a_spring() -> None:
    exact, values = simulated("hooke", 200)
    assert max(closed_errors(exact, values)) < 1e-4  # second order: (pi / 200)^2 / 24 or so


def test_the_damped_collision_converges_on_the_closed_form() -> None:
    coarse = closed_errors(*simulated("hooke+dashpot", 100))
    fine = closed_errors(*simulated("hooke+dashpot", 400))
    assert max(coarse) < 2e-2 and max(fine) < 5e-3
    assert all(f < 0.5 * c for f, c in zip(fine, coarse, strict=True))  # it converges


def test_errors_are_relative_except_the_restitutions() -> None:
    assert error(0.9, 0.8, "restitution") == pytest.approx(0.1)
    assert error(1.1e-3, 1e-3, "contact_time") == pytest.approx(0.1)
    assert math.isnan(error(math.nan, 1.0, "energy"))
    assert math.isnan(error(1.0, 0.0, "discharge_rate"))
    assert math.isnan(closed_value(None, "restitution"))
    assert math.isnan(closed_value(ClosedForm(1e-3, 0.5), "energy"))  # energy not kept
    assert closed_value(ClosedForm(1e-3, 1.0, True), "energy") == 1.0


def test_named_models_and_model_files(tmp_path: Path) -> None:
    paper = resolve("paper", PLUGINS)
    assert list(paper.forces) == ["hertz", "normal_dashpot", "viscous_shear", "cundall"]
    assert paper.forces["normal_dashpot"] == {"gamma": 500.0}
    assert list(resolve("hooke", PLUGINS).forces) == ["hooke"]
    path = tmp_path / "mine.toml"
    path.write_text(
        '[forces.hooke]\nk = 1e5\n[integrator]\nname = "gear5"\n[numerics]\nthreads = 1\n'
    )
    mine = resolve(str(path), PLUGINS)
    assert mine.name == "mine" and mine.forces == {"hooke": {"k": 1e5}}
    assert mine.integrators(["velocity_verlet", "semi_implicit_euler"]) == ["gear5"]
    tables = mine.tables("gear5", "float32")
    assert tables["numerics"] == {"threads": 1, "dtype": "float32"}


@pytest.mark.parametrize(
    ("text", "field", "reason"),
    [
        ("[hopper]\ntheta = 30.0\n", ": hopper", "not a model table"),
        ("[integrator]\nname = 'gear5'\n", ": forces", "a model needs a [forces] table"),
        ("[forces.hertz]\nY = -1.0\n", "mine: forces.hertz.Y", "> 0"),
        ("[forces.nope]\nx = 1.0\n", "mine: forces.nope", "unknown"),
        ("[forces]\nhertz = 3\n", ": forces.hertz", "table of parameters"),
        ('[forces.hooke]\nk = 1.0\n[numerics]\ndtype = "float32"\n', ": numerics.dtype", "--dtype"),
    ],
)
def test_a_bad_model_file_is_refused_by_its_field(
    tmp_path: Path, text: str, field: str, reason: str
) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(text)
    with pytest.raises(Exception) as caught:
        resolve(str(path), PLUGINS)
    assert field in str(caught.value) and reason in str(caught.value).lower()


def test_an_unknown_model_names_the_known_ones() -> None:
    with pytest.raises(SceneError) as caught:
        resolve("pepper", PLUGINS)
    assert caught.value.field == "MODEL" and "paper" in caught.value.reason


def test_the_grid_and_its_converged_runs() -> None:
    comparison = plan(["paper", "hooke"], ["velocity_verlet", "gear5"], [1e-4, 2e-4])
    tasks = comparison.tasks()
    references = [t for t in tasks if t["reference"]]
    assert len(references) == 2 * 3  # a converged run per model and case
    assert {t["dt"] for t in references} == {1e-4 / REFINE}
    assert {t["integrator"] for t in references} == {"velocity_verlet"}
    assert len(tasks) - len(references) == 2 * 2 * 2 * 1 * 3
    assert len({t["key"] for t in tasks}) == len(tasks)


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["pepper"], "MODEL = 'pepper'"),
        (["paper", "--dt", "-1e-4"], "--dt = -0.0001: must be finite and > 0"),
        (["paper", "--dt", "abc"], "--dt = 'abc': not a number"),
        (["paper", "--dt", "nan"], "--dt = nan"),
        (["paper", "--dtype", "float16"], "--dtype = 'float16'"),
        (["paper", "--integrators", "leapfrog"], "leapfrog"),
        (["paper", "--workers", "0"], "--workers = 0"),
        (["paper", "paper"], "MODEL = 'paper': given twice"),
        # several dts are read as such (the dtype is what is refused), a negative one too
        (["paper", "--dt", "1e-4", "2e-4", "--dtype", "float16"], "--dtype = 'float16'"),
        (["paper", "--dt", "1e-4", "-2e-4"], "--dt = -0.0002: must be finite and > 0"),
        (["paper", "--dtype", "float32", "float32"], "--dtype = ['float32', 'float32']: given"),
        (["paper", "--integrators", "gear5", "gear5"], "--integrators = ['gear5', 'gear5']"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], said: str
) -> None:
    out = tmp_path / "out"
    assert main(["compare", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and said in err, err
    assert not out.exists()


def test_a_model_file_without_forces_is_refused_by_the_command(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "empty.toml"
    path.write_text("[numerics]\nthreads = 1\n")
    assert main(["compare", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "forces" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def fake_results(tasks: list[dict]) -> dict[str, dict]:
    """Results whose every quantity is 1 + 10 dt (a first-order error), costs 1 / dt µs."""
    out = {}
    for task in tasks:
        quantities = QUANTITIES[task["case"]]
        values = {q: 1.0 + 10.0 * task["dt"] for q in quantities}
        noise = {q: 1e-3 for q in quantities if task["case"] == "hopper"}
        cost = 1e-6 / task["dt"] * (2.0 if task["dtype"] == "float64" else 1.0)
        out[task["key"]] = {"values": values, "noise": noise, "cost": cost, "status": "ok"}
    return out


def test_rows_errors_and_fronts_of_known_results() -> None:
    comparison = plan(["hooke"], ["velocity_verlet"], [1e-4, 2e-4], ["float64", "float32"])
    tasks = comparison.tasks()
    forms = {"hooke": ClosedForm(1.0, 1.0, conserves_energy=True)}
    table = rows(tasks, fake_results(tasks), forms)
    assert len(table) == 2 * 2 * 5  # dts x dtypes x quantities
    reference = 1.0 + 10.0 * comparison.reference_dt
    for r in table:
        expected = 1.0 + 10.0 * r["dt"]
        if r["case"] == "collision.restitution":
            assert r["error"] == pytest.approx(expected - reference)
        else:
            assert r["error"] == pytest.approx(expected / reference - 1.0)
        if r["case"] in ("hopper.discharge_rate", "hopper.probe_variance"):
            assert math.isnan(r["closed_form_error"]) and r["noise"] == 1e-3
        else:
            assert r["closed_form_error"] == pytest.approx(abs(expected - 1.0))
        # float32 costs half: at each dt it beats float64, which is never on the front
        assert r["front"] == (r["dtype"] == "float32")


def test_the_outputs_without_matplotlib_leave_no_stale_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    comparison = plan(["hooke"], ["velocity_verlet"], [1e-4])
    tasks = comparison.tasks()
    table = rows(tasks, fake_results(tasks), {"hooke": None})
    (tmp_path / "pareto.png").write_bytes(b"an earlier comparison's figure")
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    written = write_outputs(tmp_path, table, comparison, "granflow compare hooke")
    assert not (tmp_path / "pareto.png").exists()
    assert "pareto.png left out" in capsys.readouterr().err
    names = {p.name for p in written}
    assert names == {"compare.parquet", "compare.csv", "compare.json", "pareto.md"}
    assert pq.read_table(tmp_path / "compare.parquet").num_rows == len(table) == 5
    text = (tmp_path / "pareto.md").read_text()
    assert "Written by `granflow compare hooke`" in text
    assert len([line for line in front_table(table) if line.startswith("| collision")]) == 2
