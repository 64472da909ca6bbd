"""Studies on Dask: the table, hashes equal to lone runs, nothing recomputed, failures as
rows, a killed worker and a killed sweep completed exactly once, bad specs refused."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

import granflow  # noqa: E402
from granflow.analysis.beverloo import RHO, beverloo_law  # noqa: E402
from granflow.cli import main  # noqa: E402
from granflow.plotting.study import write_plots  # noqa: E402
from granflow.study import load_spec, local_client, plan, run_key  # noqa: E402
from granflow.study.beverloo import beverloo_fits  # noqa: E402
from granflow.study.table import read_table  # noqa: E402

SUMMARY_KEYS = ("particles_remaining", "particles_discharged", "max_overlap_ratio", "steps")


@pytest.fixture(scope="module")
def client() -> Any:
    """One LocalCluster of two single-threaded worker processes for the whole module."""
    with local_client(workers=2) as c:
        yield c


def spec(steps: int = 300, seeds: list[int] | None = None, **sweep: Any) -> dict[str, Any]:
    """A small_hopper study cut to ``steps``."""
    table = {"scene": "small_hopper", "steps": steps, "seeds": seeds or [1, 2], **sweep}
    return {"sweep": table}


def mtimes(folder: Path) -> dict[str, int]:
    return {str(p): p.stat().st_mtime_ns for p in folder.glob("runs/*/summary.json")}


def test_table_rows_columns_and_aggregate(client: Any, tmp_path: Path) -> None:
    grid = {"hopper.outlet": [6.0, 8.0], "forces.cundall.mu": [0.0, 0.5]}
    table = granflow.sweep(spec(grid=grid), client=client, out=tmp_path, quiet=True)
    rows = table.to_pylist()
    assert len(rows) == 8 and len({r["key"] for r in rows}) == 8
    lead = ["seed", "hopper.outlet", "forces.cundall.mu", "status", "error", "wall_time_s"]
    assert table.column_names[:6] == lead
    assert {"state_sha256", *SUMMARY_KEYS} <= set(table.column_names)
    assert {(r["hopper.outlet"], r["forces.cundall.mu"], r["seed"]) for r in rows} == {
        (D, mu, s) for D in (6.0, 8.0) for mu in (0.0, 0.5) for s in (1, 2)
    }
    assert all(r["status"] == "ok" and r["error"] is None for r in rows)
    assert read_table(tmp_path / "results.parquet").to_pylist() == rows
    assert (tmp_path / "results.csv").read_text().count("\n") == 9
    agg = read_table(tmp_path / "aggregate.parquet").to_pylist()
    assert len(agg) == 4 and all(a["runs"] == 2 and a["wall_time_s.n"] == 2 for a in agg)
    first = [r["wall_time_s"] for r in rows[:2]]
    assert agg[0]["wall_time_s.mean"] == pytest.approx(np.mean(first))
    assert agg[0]["wall_time_s.sem"] == pytest.approx(np.std(first, ddof=1) / math.sqrt(2))
    assert [p.name for p in write_plots(tmp_path)] == [
        "plot_hopper.outlet.png",
        "plot_forces.cundall.mu.png",
    ]


def test_hashes_equal_lone_cli_runs(client: Any, tmp_path: Path) -> None:
    study = spec(5000, grid={"forces.cundall.mu": [0.3]}, remaining_at=[2500])
    rows = granflow.sweep(study, client=client, out=tmp_path / "s", quiet=True).to_pylist()
    assert all(r["max_overlap_ratio"] > 0 for r in rows)  # the particles met
    assert all(r["particles_remaining_at_2500"] >= r["particles_remaining"] for r in rows)
    for r in rows:
        out = tmp_path / f"lone{r['seed']}"
        args = ["run", "small_hopper", "--steps", "5000", "--seed", str(r["seed"])]
        args += ["--set", "forces.cundall.mu=0.3", "--no-record", "--quiet", "--out", str(out)]
        assert main(args) == 0
        assert json.loads((out / "summary.json").read_text())["state_sha256"] == r["state_sha256"]


def test_second_call_recomputes_nothing_and_a_removed_run_only(client: Any, tmp_path: Path) -> None:
    study = spec(grid={"hopper.outlet": [6.0, 7.0]})
    first = granflow.sweep(study, client=client, out=tmp_path, quiet=True).to_pylist()
    before = mtimes(tmp_path)
    assert len(before) == 4
    again = granflow.sweep(study, client=client, out=tmp_path, quiet=True).to_pylist()
    assert again == first and mtimes(tmp_path) == before
    removed = Path(sorted(before)[0])
    removed.unlink()
    third = granflow.sweep(study, client=client, out=tmp_path, quiet=True).to_pylist()
    after = mtimes(tmp_path)
    changed = [p for p in after if after[p] != before.get(p)]
    assert changed == [str(removed)]
    assert [r["state_sha256"] for r in third] == [r["state_sha256"] for r in first]


def test_failed_runs_are_rows_and_are_not_rerun(client: Any, tmp_path: Path) -> None:
    grid = {"scene.dt": [2e-4, 0.01], "stability.preflight": ["off"]}
    rows = granflow.sweep(spec(grid=grid), client=client, out=tmp_path, quiet=True).to_pylist()
    assert [r["status"] for r in rows] == ["ok", "ok", "failed", "failed"]
    failed = rows[2]
    assert failed["error"].startswith("InstabilityError: unstable at step")
    assert "\n" not in failed["error"] and failed["state_sha256"] is None
    errors = sorted(tmp_path.glob("runs/*/error.json"))
    stamp = [p.stat().st_mtime_ns for p in errors]
    assert len(errors) == 2
    granflow.sweep(spec(grid=grid), client=client, out=tmp_path, quiet=True)
    assert [p.stat().st_mtime_ns for p in errors] == stamp
    agg = read_table(tmp_path / "aggregate.parquet").to_pylist()
    assert [a["failed"] for a in agg] == [0, 2]


def test_analysis_scalars_join_the_table(client: Any, tmp_path: Path) -> None:
    study = spec(2000, seeds=[3], record=["mcap"], analyze=True)
    (row,) = granflow.sweep(study, client=client, out=tmp_path, quiet=True).to_pylist()
    assert row["status"] == "ok"
    assert {"discharge_rate", "spectrum_slope", "stagnant_particles", "frames"} <= set(row)
    assert (tmp_path / "runs" / row["key"] / "run.mcap").is_file()


BAD_SPECS = [
    ({"sweep": {"scene": "small_hopper", "sweeps": 1}}, "sweep.sweeps"),
    ({"sweep": {"scene": "nope"}}, "scene"),
    ({"sweep": {"scene": "small_hopper", "seeds": "x"}}, "sweep.seeds"),
    ({"sweep": {"scene": "small_hopper", "steps": -1}}, "sweep.steps"),
    ({"sweep": {"scene": "small_hopper", "grid": {"hopper.outlett": [1]}}}, "hopper.outlett"),
    ({"sweep": {"scene": "small_hopper", "grid": {"hopper.outlet": [8, 0.5]}}}, "hopper.outlet"),
    ({"sweep": {"scene": "small_hopper", "grid": {"forces.cundall.muu": [1]}}}, "cundall.muu"),
    ({"sweep": {"scene": "small_hopper", "grid": {"scene.seed": [1]}}}, "sweep.grid.scene.seed"),
    ({"sweep": {"scene": "small_hopper", "analyze": True}}, "sweep.analyze"),
]


@pytest.mark.parametrize(("data", "field"), BAD_SPECS)
def test_bad_specs_exit_2_with_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], data: dict, field: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(_toml(data))
    out = tmp_path / "study"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]
    assert not out.exists()


def _toml(data: dict[str, Any]) -> str:
    """Just enough TOML for the specs above."""
    table = data["sweep"]
    lines = ["[sweep]"] + [f"{k} = {json.dumps(v)}" for k, v in table.items() if k != "grid"]
    lines += ["[sweep.grid]"] + [
        f'"{k}" = {json.dumps(v)}' for k, v in table.get("grid", {}).items()
    ]
    return "\n".join(lines) + "\n"


def test_builtin_studies_are_listed_and_valid(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "--list"]) == 0
    listing = capsys.readouterr().out
    names = ("fig1_seeds", "beverloo", "friction", "waves", "unknowns", "fill")
    for name in (*names, "precision", "rotation"):
        assert name in listing
    rotation = plan(load_spec("rotation"))
    assert len(rotation) == 24
    by_cell = {t["cells"]["rotation"]: t["scene"] for t in rotation}
    assert "rotation" not in by_cell["off"] and by_cell["on"]["rotation"] == {"inertia": "sphere"}
    assert by_cell["rolling"]["forces"]["rolling_resistance"] == {"mu_r": 0.1}
    precision = plan(load_spec("precision"))
    assert len(precision) == 32
    assert {t["scene"]["numerics"]["dtype"] for t in precision} == {"float64", "float32"}
    waves = plan(load_spec("waves"))
    assert len(waves) == 16 and {t["scene"]["hopper"]["theta"] for t in waves} == {10, 30, 60, 90}
    bev = plan(load_spec("beverloo"))
    assert len(bev) == 36 and {t["cells"]["hopper.outlet"] for t in bev} == set(range(5, 14))
    timed = {"scene": "fig1", "seconds": 10.0, "seeds": [1, 2], "grid": {"scene.dt": [5e-5, 1e-4]}}
    by_time = plan(load_spec({"sweep": timed}))  # seconds become steps at each dt
    assert {t["steps"] for t in by_time if t["cells"]["scene.dt"] == 1e-4} == {100000}
    assert len({t["key"] for t in by_time}) == len(by_time) == 4


def test_run_key_is_a_content_hash() -> None:
    a = {"scene": {"seed": 1, "dt": 2e-4}, "hopper": {"outlet": 8.0}}
    b = {"hopper": {"outlet": 8.0}, "scene": {"dt": 2e-4, "seed": 1}}
    assert run_key(a, 100) == run_key(b, 100) != run_key(a, 101)


def test_import_granflow_does_not_import_dask() -> None:
    code = "import sys, granflow; assert not {'dask', 'distributed', 'pyarrow'} & set(sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_beverloo_fits_recover_the_law() -> None:
    rng = np.random.default_rng(0)
    rows = [
        {"hopper.outlet": D, "discharge_rate": float(beverloo_law(D, 0.6, 1.4, RHO) + rng.normal())}
        for D in np.arange(5.0, 13.0)
        for _ in range(3)
    ]
    (fit,) = beverloo_fits(rows, [], 10.0)
    assert fit["fixed"]["C"] == pytest.approx(0.6, abs=3 * fit["fixed"]["C_err"] + 0.01)
    assert fit["free"]["beta"] == pytest.approx(1.5, abs=3 * fit["free"]["beta_err"] + 0.05)


def test_a_killed_worker_still_gives_the_full_table(client: Any, tmp_path: Path) -> None:
    study = spec(6000, seeds=[1, 2, 3, 4])
    result: dict[str, Any] = {}
    thread = threading.Thread(
        target=lambda: result.update(
            table=granflow.sweep(study, client=client, out=tmp_path, quiet=True)
        )
    )
    thread.start()
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob("runs/*")) and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.1)  # in the middle of a run
    assert len(mtimes(tmp_path)) < 4
    victim = next(iter(client.run(os.getpid).values()))
    os.kill(victim, signal.SIGKILL)
    thread.join(120)
    rows = result["table"].to_pylist()
    assert [r["seed"] for r in rows] == [1, 2, 3, 4]
    assert all(r["status"] == "ok" for r in rows) and len({r["key"] for r in rows}) == 4
    client.wait_for_workers(2, timeout=60)


def _descendants(pid: int) -> list[int]:
    import psutil

    return [p.pid for p in psutil.Process(pid).children(recursive=True)]


def test_a_killed_sweep_is_completed_by_calling_it_again(client: Any, tmp_path: Path) -> None:
    path = tmp_path / "study.toml"
    path.write_text(
        '[sweep]\nscene = "small_hopper"\nsteps = 4000\nseeds = [1, 2, 3, 4, 5, 6, 7, 8]\n'
    )
    out = tmp_path / "study"
    command = [sys.executable, "-m", "granflow", "sweep", str(path), "--out", str(out)]
    proc = subprocess.Popen([*command, "--workers", "2", "--quiet"], stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while not list(out.glob("runs/*/summary.json")) and time.monotonic() < deadline:
            time.sleep(0.02)
        tree = _descendants(proc.pid)
    finally:
        proc.kill()
        proc.wait()
    for pid in tree:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    before = mtimes(out)
    assert 1 <= len(before) < 8 and not (out / "results.parquet").exists()
    rows = granflow.sweep(path, client=client, out=out, quiet=True).to_pylist()
    assert [r["seed"] for r in rows] == list(range(1, 9))
    assert all(r["status"] == "ok" for r in rows)
    after = mtimes(out)
    assert len(after) == 8 and all(after[p] == t for p, t in before.items())


def test_a_run_folder_another_process_writes_is_waited_for_and_kept(tmp_path: Path) -> None:
    from granflow.study.runner import execute

    task = plan(load_spec(spec(steps=200, seeds=[1])))[0]
    folder = tmp_path / "runs" / task["key"]
    other = subprocess.Popen(
        [sys.executable, "-m", "granflow", "run", "small_hopper", "--steps", "3000"]
        + ["--quiet", "--out", str(folder)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    files: dict[str, Any] = {}
    worker = threading.Thread(target=lambda: files.update(execute(task, str(tmp_path))))
    try:
        deadline = time.monotonic() + 60
        while not (folder / "run.mcap").exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        os.kill(other.pid, signal.SIGSTOP)  # held mid-run while the worker comes
        worker.start()
        worker.join(3.0)
        waited = worker.is_alive()
        os.kill(other.pid, signal.SIGCONT)
        assert other.wait(120) == 0
        worker.join(60)
    finally:
        if other.poll() is None:
            os.killpg(other.pid, signal.SIGKILL)
            other.wait()
    assert waited and not worker.is_alive()
    written = json.loads((folder / "summary.json").read_text())
    assert written["steps"] == 3000 and files["summary"] == written  # the other run's, kept
    assert not (folder / "error.json").exists()


def test_sweep_command_needs_a_spec_and_plot_needs_a_study(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sweep"]) == 2
    assert main(["sweep", "--plot", str(tmp_path / "none")]) == 2
    assert main(["sweep", "small_hopper_study_that_does_not_exist"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert [line.split(" = ")[0] for line in err] == [
        "granflow: error: spec",
        "granflow: error: --plot",
        "granflow: error: spec",
    ]


def test_an_existing_cluster_by_its_address(client: Any, tmp_path: Path) -> None:
    path = tmp_path / "study.toml"
    path.write_text('[sweep]\nscene = "two_discs"\nseeds = [1, 2]\n')
    address = client.scheduler.address
    out = tmp_path / "study"
    assert main(["sweep", str(path), "--scheduler", address, "--out", str(out), "--quiet"]) == 0
    rows = read_table(out / "results.parquet").to_pylist()
    assert [(r["seed"], r["status"]) for r in rows] == [(1, "ok"), (2, "ok")]


def test_progress_line_counts_done_failed_and_eta() -> None:
    import io

    from granflow.study.progress import SweepProgress

    stream = io.StringIO()
    progress = SweepProgress(3, stream=stream)
    progress.update()
    progress.update(failed=True)
    progress.close()
    last = stream.getvalue().rstrip("\n").split("\r")[-1]
    assert last.startswith("sweep: 2/3 runs done, 1 failed, ETA")
    quiet = io.StringIO()
    SweepProgress(3, enabled=False, stream=quiet).update()
    assert quiet.getvalue() == ""
    log = io.StringIO()
    lines = SweepProgress(3, stream=log, lines=True)
    lines.update()
    lines.update(failed=True)
    lines.close()
    assert [x[:31] for x in log.getvalue().splitlines()] == [
        "sweep: 1/3 runs done, 0 failed,",
        "sweep: 2/3 runs done, 1 failed,",
    ]
    other = io.StringIO()
    SweepProgress(2, stream=other, lines=True, what="compare").update()
    assert other.getvalue().startswith("compare: 1/2 runs done, 0 failed,")  # its command's word


def test_the_readme_spec_plans_and_grid_keys_refine_variants() -> None:
    import re
    import tomllib

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = re.findall(r"```toml\n(\[sweep\].*?)```", readme, flags=re.S)[0]
    tasks = plan(load_spec(tomllib.loads(block)))
    assert len(tasks) == 16 and tasks[-1]["cells"]["method"] == "gear5"
    assert tasks[-1]["scene"]["integrator"]["name"] == "gear5"
    variant = {"paper": {"forces": {"hertz": {"Y": 1e6}, "cundall": {"k_s": 1e3, "mu": 0.5}}}}
    study = spec(grid={"forces.cundall.mu": [0.1]}, variants={"model": variant})
    forces = plan(load_spec(study))[0]["scene"]["forces"]
    assert set(forces) == {"hertz", "cundall"} and forces["cundall"]["mu"] == 0.1


def test_set_and_unset_apply_to_every_run_before_the_grid() -> None:
    study = spec(
        set={"forces.viscous_shear.gamma_s": 10.0, "hopper.outlet": 6.0},
        unset=["forces.cundall"],
        grid={"hopper.outlet": [7.0, 9.0]},
    )
    tasks = plan(load_spec(study))
    assert [t["scene"]["hopper"]["outlet"] for t in tasks] == [7.0, 7.0, 9.0, 9.0]
    for task in tasks:
        assert "cundall" not in task["scene"]["forces"]
        assert task["scene"]["forces"]["viscous_shear"]["gamma_s"] == 10.0


@pytest.mark.parametrize(
    ("sweep", "field"),
    [
        ({"set": {"hopper": 1}}, "sweep.set.hopper"),
        ({"set": {"scene.seed": 3}}, "sweep.set.scene.seed"),
        ({"set": {"hopper.theta": "wide"}}, "sweep.set.hopper.theta"),
        ({"unset": ["forces.nothing"]}, "sweep.unset"),
        ({"unset": "forces.cundall"}, "sweep.unset"),
    ],
)
def test_bad_set_and_unset_name_their_field(sweep: dict[str, Any], field: str) -> None:
    with pytest.raises(granflow.SceneError) as caught:
        plan(load_spec(spec(**sweep)))
    assert caught.value.field == field
