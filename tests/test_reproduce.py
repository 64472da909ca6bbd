"""The reproduce pipeline end to end on the sweep engine, briefly (its numbers mean nothing
at this length), and the claims computed from ensembles of known numbers."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

import granflow
from granflow.cli import main
from granflow.errors import SceneError

pytest.importorskip("distributed")

from granflow.paper import ENSEMBLES, Ensemble, RunResult  # noqa: E402
from granflow.paper.numbers import Estimate, fig1_numbers, spectrum_numbers  # noqa: E402
from granflow.study import plan  # noqa: E402


def test_unset_removes_a_table() -> None:
    scene = granflow.load_scene("fig3")
    assert "cundall" in scene.table("forces")
    stripped = granflow.Scene.load("fig3", unset=["forces.cundall"])
    assert "cundall" not in stripped.table("forces")
    with pytest.raises(SceneError, match="forces.nothing"):
        granflow.Scene.load("fig3", unset=["forces.nothing"])


def test_every_ensemble_plans_with_the_probe_and_the_jam_stop() -> None:
    sizes = {}
    for ensemble in ENSEMBLES:
        tasks = plan(ensemble.spec())
        sizes[ensemble.label] = len(tasks)
        for task in tasks:
            observers = task["scene"]["observers"]
            assert observers["density"]["top"] == 60.0
            assert task["scene"]["controllers"]["clogs"]["stop_after"] > 0
            assert "mcap" in observers
        assert len({t["key"] for t in tasks}) == len(tasks)
    assert sizes["fig1"] >= 8 and sizes["fig3"] >= 4
    assert min(sizes.values()) >= 4
    long = plan(next(e for e in ENSEMBLES if e.label == "fig3").spec())[0]
    assert long["steps"] * long["scene"]["scene"]["dt"] >= 300  # a decade of spectrum
    no_friction = plan(next(e for e in ENSEMBLES if e.label == "fig3_no_friction").spec())[0]
    assert "cundall" not in no_friction["scene"]["forces"]
    rotation = plan(next(e for e in ENSEMBLES if e.label == "fig1_rotation").spec())
    assert [t["seed"] for t in rotation] == list(range(1, 9))
    assert all(t["scene"]["rotation"] == {"inertia": "sphere"} for t in rotation)
    assert (
        "rotation" not in plan(next(e for e in ENSEMBLES if e.label == "fig1").spec())[0]["scene"]
    )


def test_reproduce_quick_writes_table_json_and_figures(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out, runs = tmp_path / "results", tmp_path / "runs"
    args = ["reproduce", "--quick", "--workers", "2", "--out", str(out), "--runs", str(runs)]
    args += ["--only", "fig1", "--only", "fig1_rotation", "--only", "fig4", "--only", "waves"]
    assert main(args) == 0
    table = (out / "results.md").read_text()
    assert "Mode: **quick**" in table
    assert 'Fig. 1 (θ = 30°): "close to the outlet large holes appear' in table
    assert "θ = 150°" in table
    assert 'Rotation: "omission of the rotational degree of freedom' in table
    results = json.loads((out / "results.json").read_text())
    assert results["mode"] == "quick"
    assert set(results["claims"]) == {"fig1", "rotation", "waves"}
    assert results["claims"]["rotation"]["on"]["seeds"] == [1, 2]
    assert results["claims"]["fig1"]["seeds"] == [1, 2]
    assert set(results["claims"]["waves"]) == {"fig1", "theta"}  # fig2 was not run
    assert set(results["claims"]["waves"]["theta"]) == {"10", "30"}
    assert [s["seed"] for s in results["fig4"]["seeds"]] == [1, 2]
    assert (out / "fig1_snapshots.png").is_file() and (out / "waves_theta.png").is_file()
    records = sorted(runs.glob("fig4/runs/*/run.mcap"))
    assert len(records) == 2
    first = [r.stat().st_mtime_ns for r in records]
    assert main(args) == 0  # a second reproduce runs nothing again
    assert [r.stat().st_mtime_ns for r in records] == first


def test_reproduce_refuses_an_unknown_ensemble(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "--quick", "--only", "fig9"]) == 2
    assert "fig9" in capsys.readouterr().err


def _result(runs: list[dict[str, Any]]) -> RunResult:
    rows = [{"seed": k + 1, "key": f"k{k}", "status": "ok"} | r for k, r in enumerate(runs)]
    return RunResult(Ensemble("test", "fig1"), rows, Path("."), {})


def test_estimate_is_the_mean_and_seed_standard_error() -> None:
    est = Estimate.of([1.0, 2.0, 3.0, None, math.nan])
    assert est.mean == 2.0 and est.n == 3
    assert est.sem == pytest.approx(1.0 / math.sqrt(3))
    assert Estimate.of([5.0]).sem is None and Estimate.of([]).mean is None
    assert Estimate.of([1.0, 2.0, 3.0]).text() == "2 ± 0.58"


def test_fig1_numbers_over_seeds() -> None:
    runs = [
        {
            "summary": {
                "steps": 140000,
                "simulated_time": 28.0,
                "particles_remaining": left,
                "particles_remaining_at_100000": 400 + left,
            },
            "analysis": {
                "discharge_rate": rate,
                "discharge_rate_err": 4.0,
                "flowing_at_end": left > 0,
            },
        }
        for rate, left in ((48.0, 100), (50.0, 0), (52.0, 80))
    ]
    n = fig1_numbers(_result(runs))
    assert n["seeds"] == [1, 2, 3] and n["runs"] == 3
    assert n["discharge_rate"] == pytest.approx(50.0)
    assert n["discharge_rate_sem"] == pytest.approx(2.0 / math.sqrt(3))
    assert n["discharge_rate_fit_err"] == 4.0
    assert n["left_at_140k"] == pytest.approx(60.0) and n["left_at_100k"] == pytest.approx(460)
    assert n["flowing_at_140k"] == 2


def test_the_rotation_row_pairs_the_seeds_and_agrees_within_two_combined_errors() -> None:
    """The rotation claim: each variant's rate over its seeds, the difference paired over
    the seeds both measured, and "reproduced" only when the two rates agree within two
    combined seed errors (the table's one rule)."""
    from granflow.paper import Reproduction, claims
    from granflow.paper.numbers import claim_numbers

    def ensemble(rates: list[float | None]) -> RunResult:
        runs = [
            {
                "summary": {"steps": 140000, "simulated_time": 28.0, "particles_remaining": 0},
                "analysis": {"discharge_rate": rate, "flowing_at_end": False},
            }
            for rate in rates
        ]
        return _result(runs)

    def row(off: list[float | None], on: list[float | None]) -> tuple[dict[str, Any], str]:
        done = Reproduction({"fig1": ensemble(off), "fig1_rotation": ensemble(on)}, {})
        numbers = claim_numbers(done)
        rotation = [r for r in claims(done, numbers) if r["claim"].startswith("Rotation")]
        assert len(rotation) == 1
        return numbers["rotation"], rotation[0]["verdict"]

    n, verdict = row([48.0, 50.0, 52.0, 46.0], [80.0, 84.0, 82.0, None])
    assert n["paired_seeds"] == [1, 2, 3]
    assert n["rate_difference"] == pytest.approx(32.0)
    assert n["rate_difference_sem"] == pytest.approx(2.0 / math.sqrt(3))
    assert n["on"]["discharge_rate"] == pytest.approx(82.0) and n["on"]["runs"] == 4
    assert verdict == (
        "not reproduced: discharge rate with rotation: 82 ± 1.2 against 49 ± 1.3: differs "
        "(19.1 σ); left at 100,000 steps with rotation: not decidable"
    )
    same = row([48.0, 50.0, 52.0], [49.0, 51.0, 53.0])[1]  # 1 < 2 x 1.63
    assert same.startswith("reproduced: discharge rate with rotation: ")
    assert same.split(": ")[3] == "agrees (0.6 σ); left at 100,000 steps with rotation"
    apart = row([48.0, 50.0, 52.0], [54.0, 56.0, 58.0])[1]
    assert apart.startswith("not reproduced: ") and "differs (3.7 σ)" in apart
    assert row([48.0], [80.0])[1].startswith("not decidable: ")  # one seed: no seed error


def test_spectrum_numbers_leave_out_jammed_runs_and_combine_the_errors() -> None:
    def run(slope: float | None, jam: float | None = None) -> dict[str, Any]:
        analysis = {
            "spectrum_slope": slope,
            "spectrum_slope_err": 0.05,
            "spectrum_slope_band_err": 0.3,
            "spectrum_band_hz": [0.04, 0.5],
            "spectrum_band_bins": 40,
            "spectrum_band_decades": 1.1,
            "high_band_hz": [0.6, 4.0],
            "high_band_slope": -2.0,
            "null_high_band_slope": -2.2,
            "null_variance_ratio": 3.0,
            "spectrum_duration_s": 330.0,
            "jammed_at_s": jam,
        }
        return {"summary": {"simulated_time": 340.0}, "analysis": analysis}

    n = spectrum_numbers(_result([run(-2.0), run(-2.4), run(None, jam=16.0), run(-2.2)]))
    assert n["jammed_seeds"] == [3] and n["seeds"] == [1, 2, 4]
    assert n["measurable_seeds"] == [1, 2, 4]
    assert n["low_band_slope"] == pytest.approx(-2.2)
    sem = Estimate.of([-2.0, -2.4, -2.2]).sem
    assert n["low_band_slope_seed_sem"] == pytest.approx(sem)
    assert n["low_band_slope_err"] == pytest.approx(math.hypot(sem, 0.3))
    assert n["low_band_hz"] == [0.04, 0.5] and n["low_band_bins"] == 40
    assert n["null_high_band_slope"] == -2.2 and n["null_variance_ratio"] == 3.0
    none = spectrum_numbers(_result([run(None)]))
    assert none["low_band_slope"] is None and none["low_band_slope_err"] is None


def test_the_readme_table_is_written_from_results_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from granflow.paper.readme import BEGIN, END, table_markdown, update_readme

    rows = [
        {"claim": "c", "measured": "1 ± 0.1", "verdict": "reproduced", "runs": "", "figure": ""}
    ]
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\n{BEGIN}\nold table\n{END}\n\nafter\n")
    update_readme(readme, rows)
    assert readme.read_text() == f"# x\n\n{BEGIN}\n{table_markdown(rows)}\n{END}\n\nafter\n"
    bare = tmp_path / "BARE.md"
    bare.write_text("no markers\n")
    assert main(["reproduce", "--readme", str(bare), "--runs", str(tmp_path / "r")]) == 2
    assert "--readme" in capsys.readouterr().err
    assert main(["reproduce", "--quick", "--readme", str(readme)]) == 2
    assert not (tmp_path / "r").exists()


def test_the_readme_results_table_is_the_one_in_results_json() -> None:
    """README.md's Results table, row by row, against docs/results/results.json's."""
    from granflow.paper.readme import block, rows_in, rows_of, table_markdown

    root = Path(__file__).resolve().parents[1]
    text = (root / "README.md").read_text()
    readme = rows_in(text)
    stored = rows_of(root / "docs/results/results.json")
    assert [r["claim"] for r in readme] == [r["claim"] for r in stored]
    for shown, row in zip(readme, stored, strict=True):
        assert shown == {k: row[k] for k in ("claim", "measured", "verdict")}, row["claim"]
    start, end = block(text)
    assert text[start:end].strip() == table_markdown(stored)  # nothing else in the block


def _earlier(out: Path, mode: str) -> dict[str, Any]:
    """A results.json as a reproduce of fig1 and the waves study would have left it."""
    seeds = [
        {
            "seed": seed,
            "summary": {"steps": 3000, "simulated_time": 0.6, "particles_remaining": left},
            "analysis": {"discharge_rate": rate, "flowing_at_end": True},
        }
        for seed, rate, left in ((1, 48.0, 900), (2, 50.0, 880))
    ]
    theta = {"30": {"seeds": [1, 2], "duration_s": 0.6, "lab_speed": -3.0}}
    theta["30"] |= {"lab_speed_sem": 0.5, "relative_speed": 1.0, "relative_speed_sem": 0.5}
    waves = {"theta": theta}
    content = {
        "mode": mode,
        "claims": {"fig1": {"stale": True}, "waves": waves},
        "table": [],
        "fig1": {"summary": seeds[0]["summary"], "analysis": seeds[0]["analysis"], "seeds": seeds},
    }
    out.mkdir(parents=True)
    (out / "results.json").write_text(json.dumps(content))
    return content


def test_reproduce_only_updates_its_parts_and_keeps_the_other_finished_rows(
    tmp_path: Path,
) -> None:
    out, runs = tmp_path / "results", tmp_path / "runs"
    earlier = _earlier(out, "quick")
    args = ["reproduce", "--quick", "--workers", "1", "--out", str(out), "--runs", str(runs)]
    assert main([*args, "--only", "fig4"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["fig1"] == earlier["fig1"]  # kept as it was written
    assert [s["seed"] for s in results["fig4"]["seeds"]] == [1, 2]  # the part that ran
    # the waves study's angles kept; the figures' holes recomputed from the kept fig1 runs
    assert results["claims"]["waves"]["theta"] == earlier["claims"]["waves"]["theta"]
    assert "fig1" in results["claims"]["waves"]
    assert results["claims"]["fig1"]["discharge_rate"] == pytest.approx(49.0)  # recomputed
    claims = [r["claim"] for r in results["table"]]
    assert any(c.startswith("Fig. 1:") for c in claims)
    assert any(c.startswith("Fig. 4 (θ = 150°)") for c in claims)
    assert any(c.startswith("Fig. 1 (θ = 30°)") for c in claims)
    again = json.loads((out / "results.json").read_text())
    assert main([*args, "--only", "fig4"]) == 0  # again: the same file
    assert json.loads((out / "results.json").read_text()) == again
    assert set(json.loads((out / "results.json").read_text())) == set(results)
    other = tmp_path / "full"
    _earlier(other, "full")  # a full reproduce's file is never merged into a quick one
    assert main([*args[:-4], "--out", str(other), "--runs", str(runs), "--only", "fig4"]) == 0
    assert "fig1" not in json.loads((other / "results.json").read_text())


def test_reproduce_runs_on_an_existing_cluster(tmp_path: Path) -> None:
    from granflow.paper import run_all
    from granflow.study import local_client

    with local_client(workers=1) as client:
        done = run_all(
            tmp_path, quick=True, only=["fig4"], scheduler=client.scheduler.address, quiet=True
        )
    fig4 = done.ensembles["fig4"]
    assert [r["seed"] for r in fig4.ok] == [1, 2]
    assert all(r["summary"]["steps"] == 3000 for r in fig4.ok)
    assert (fig4.run_dir / "analysis.npz").is_file() and "spectrum_f" not in fig4.arrays
