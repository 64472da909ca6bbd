"""``granflow reproduce``: run the paper's scenes and check each of its claims.

Every claim is measured by running scenes (never assumed), analysed with
``granflow.analysis.report``; the outcome is a table (``results.md``), the numbers
(``results.json``) and the figures, written to the output folder. The long runs take minutes;
``--quick`` runs every scene briefly to check that the pipeline works (its numbers mean
nothing).
"""

from __future__ import annotations

import copy
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .analysis.report import Analysis, analyze
from .analysis.report import write as write_analysis
from .io import write_json
from .plugins import default_manager
from .record.jsonable import jsonable
from .record.reader import read_record
from .scene import Scene
from .simulation import Simulation

PAPER_SLOPE = (-2.7, 0.2)
PAPER_FIG4_REMAINING = 314


@dataclass(frozen=True)
class RunSpec:
    """One run: a built-in scene, overrides, tables to delete, and a step count."""

    label: str
    scene: str
    overrides: tuple[str, ...] = ()
    remove: tuple[str, ...] = ()
    steps: int | None = None
    notes: str = ""

    def build(self, quick: bool) -> Scene:
        """The scene of this run (``quick``: 3,000 steps)."""
        base = Scene.load(self.scene, list(self.overrides), list(self.remove))
        data = copy.deepcopy(base.data)
        data["scene"]["name"] = self.label
        steps = 3000 if quick else self.steps
        if steps is not None:
            data["scene"]["steps"] = steps
        data.setdefault("observers", {})
        if quick:
            data["observers"].pop("snapshots", None)  # its steps lie beyond a quick run
        data["observers"]["density"] = {"top": 60.0}
        data["observers"]["clogs"] = {}
        data["observers"]["mcap"] = {"frames_every": 500, "checkpoint_every": 50_000}
        return Scene(data)

    def command(self) -> str:
        """The ``granflow run`` command that gives the same run (without the observers)."""
        parts = ["granflow run", self.scene]
        parts += [f"--set {o}" for o in self.overrides]
        parts += [f"--unset {r}" for r in self.remove]
        if self.steps:
            parts.append(f"--steps {self.steps}")
        return " ".join(parts)


LONG = 300_000  # 60 s of flow at dt = 2e-4: spectra need segments of several seconds
RUNS = [
    RunSpec("fig1", "fig1"),
    RunSpec("fig2", "fig2"),
    RunSpec("fig3", "fig3", steps=LONG),
    RunSpec(
        "fig3_no_friction",
        "fig3",
        ("forces.viscous_shear.gamma_s=10.0",),
        ("forces.cundall",),
        LONG,
        "no static friction, gamma_s = 10 << gamma = 500",
    ),
    RunSpec(
        "fig3_smooth_walls",
        "fig3",
        ("walls.diameters=[0.6]",),
        (),
        LONG,
        "one wall-disc diameter: smooth walls",
    ),
    RunSpec(
        "fig3_frictionless_walls",
        "fig3",
        ("walls.friction=false",),
        (),
        LONG,
        "no tangential force against the walls",
    ),
    RunSpec("fig3_dt1e-4", "fig3", ("scene.dt=1e-4",), (), 2 * LONG, "dt = 1e-4"),
    RunSpec("fig3_dt4e-4", "fig3", ("scene.dt=4e-4",), (), LONG // 2, "dt = 4e-4"),
    RunSpec("fig4", "fig4"),
]


@dataclass
class RunResult:
    """What one run gave: its summary, its analysis results and arrays."""

    spec: RunSpec
    run_dir: Path
    summary: dict[str, Any]
    results: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)


def _finished_record(out: Path, scene: Scene) -> bool:
    """Whether ``out`` holds a complete record of exactly this scene."""
    path = out / "run.mcap"
    if not (path.is_file() and (out / "summary.json").is_file()):
        return False
    try:
        record = read_record(path)
    except ValueError:
        return False
    return record.complete and record.info.scene == scene.data


def run_one(spec: RunSpec, runs_dir: Path, quick: bool = False, reuse: bool = False) -> RunResult:
    """Run one scene into its MCAP record (with the density probe) and analyse the record;
    with ``reuse``, a complete record of the same scene is analysed without running again."""
    scene = spec.build(quick)
    out = Path(runs_dir) / spec.label
    out.mkdir(parents=True, exist_ok=True)
    if not (reuse and _finished_record(out, scene)):
        sim = Simulation(scene, plugins=default_manager(), output_dir=out)
        sim.run()
        write_json(out / "summary.json", sim.finish())
    summary = json.loads((out / "summary.json").read_text())
    analysis: Analysis = analyze(read_record(out / "run.mcap"))
    write_analysis(analysis, out / "analysis")
    return RunResult(spec, out / "analysis", summary, analysis.results, analysis.arrays)


def run_all(
    runs_dir: Path,
    quick: bool = False,
    jobs: int | None = None,
    only: list[str] | None = None,
    reuse: bool = False,
) -> dict[str, RunResult]:
    """Every run of ``RUNS`` (or those named in ``only``), ``jobs`` at a time, longest first."""
    specs = [s for s in RUNS if only is None or s.label in only]
    specs.sort(key=lambda s: -(s.steps or 140_000))
    jobs = jobs or min(len(specs), os.cpu_count() or 1)
    args = (specs, [runs_dir] * len(specs), [quick] * len(specs), [reuse] * len(specs))
    if jobs <= 1:
        results = list(map(run_one, *args))
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            results = list(pool.map(run_one, *args))
    order = [s.label for s in RUNS]
    return {r.spec.label: r for r in sorted(results, key=lambda r: order.index(r.spec.label))}


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _slope(r: dict[str, Any]) -> str:
    if r.get("spectrum_slope") is None:
        return f"no honest band ({r.get('spectrum_note', 'too short')})"
    band = r["spectrum_band_hz"]
    return (
        f"{r['spectrum_slope']:.2f} ± {r['spectrum_slope_err']:.2f} on "
        f"[{band[0]:.2g}, {band[1]:.2g}] Hz"
    )


def _relative_variance(r: dict[str, Any]) -> float | None:
    mean, var = r.get("density_probe_mean"), r.get("density_probe_var")
    return var / mean if mean else None


def claims(runs: dict[str, RunResult]) -> list[dict[str, str]]:
    """One row per claim of the paper: the claim, what granflow measured, how to redo it."""
    rows: list[dict[str, str]] = []

    def add(claim: str, measured: str, labels: list[str], figure: str) -> None:
        present = [label for label in labels if label in runs]
        if present:
            commands = "; ".join(f"`{runs[label].spec.command()}`" for label in present)
            rows.append({"claim": claim, "measured": measured, "runs": commands, "figure": figure})

    if "fig1" in runs or "fig2" in runs:
        parts = []
        for label in ("fig1", "fig2"):
            if label in runs:
                r = runs[label].results
                parts.append(
                    f"{label}: density fluctuations travel at {_fmt(r.get('wave_speed'))} d0/s "
                    f"(> 0: upwards) where the material on the axis moves at "
                    f"{_fmt(r.get('axis_flow_speed'))} d0/s; probe variance/mean "
                    f"{_fmt(_relative_variance(r))}"
                )
        add(
            "1. Density waves: low-density holes near the outlet travel upwards (Figs. 1, 2)",
            "; ".join(parts),
            ["fig1", "fig2"],
            "fig2_space_time_density.png",
        )
    if "fig3" in runs:
        r = runs["fig3"].results
        add(
            "2. 1/f^alpha spectrum 6 d0 above the outlet with refill, slope -2.7 ± 0.2 (Fig. 3)",
            f"{_slope(r)}; one line through all bins (the paper's way): "
            f"{_fmt(r.get('spectrum_slope_all_bins'))}",
            ["fig3"],
            "fig3_spectrum.png",
        )
    if "fig3" in runs and "fig3_no_friction" in runs:
        a, b = runs["fig3"].results, runs["fig3_no_friction"].results
        add(
            "3. Without static friction (mu = 0, gamma_s << gamma) the outflow is homogeneous",
            f"probe variance/mean {_fmt(_relative_variance(b))} without friction against "
            f"{_fmt(_relative_variance(a))} with; spectrum {_slope(b)}",
            ["fig3", "fig3_no_friction"],
            "spectra_compare.png",
        )
    if "fig3_smooth_walls" in runs or "fig3_frictionless_walls" in runs:
        parts = []
        for label, name in (
            ("fig3_smooth_walls", "smooth walls"),
            ("fig3_frictionless_walls", "frictionless walls"),
        ):
            if label in runs:
                r = runs[label].results
                parts.append(
                    f"{name}: variance/mean {_fmt(_relative_variance(r))}, spectrum {_slope(r)}"
                )
        add(
            "4. Smooth walls, or no wall friction: no waves, a differently shaped spectrum",
            "; ".join(parts),
            ["fig3_smooth_walls", "fig3_frictionless_walls"],
            "spectra_compare.png",
        )
    if "fig4" in runs:
        r, s = runs["fig4"].results, runs["fig4"].summary
        add(
            f"5. theta = 150 deg: stagnant zones; {PAPER_FIG4_REMAINING} particles remain (Fig. 4)",
            f"{s['particles_remaining']} remain after {s['steps']} steps, "
            f"{r['stagnant_particles']} of them stagnant over the last "
            f"{_fmt(r['stagnant_window_s'])} s",
            ["fig4"],
            "fig4_stagnant.png",
        )
    dts = [label for label in ("fig3_dt1e-4", "fig3", "fig3_dt4e-4") if label in runs]
    if len(dts) > 1:
        parts = [
            f"dt = {runs[label].summary['dt']:g}: {_slope(runs[label].results)}" for label in dts
        ]
        add(
            "6. The spectrum does not change for dt < 5e-4 s (velocity Verlet here)",
            "; ".join(parts),
            dts,
            "dt_spectra.png",
        )
    return rows


def write_report(runs: dict[str, RunResult], out_dir: Path, quick: bool = False) -> list[Path]:
    """``results.md``, ``results.json`` and the comparison figures in ``out_dir``; both
    files say which mode (full or quick) produced them."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = claims(runs)
    mode = "quick" if quick else "full"
    lines = [
        f"Mode: **{mode}**"
        + (" (3,000 steps a run: checks the pipeline, not the physics)" if quick else ""),
        "",
        "| claim | granflow measured | runs | figure |",
        "| --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['claim']} | {r['measured']} | {r['runs']} | ![]({r['figure']}) |" for r in rows
    ]
    table = out_dir / "results.md"
    table.write_text("\n".join(lines) + "\n")
    numbers = {"mode": mode} | {
        label: {"summary": run.summary, "analysis": run.results} for label, run in runs.items()
    }
    write_json(out_dir / "results.json", jsonable(numbers))
    written = [table, out_dir / "results.json"]
    try:
        from .reproduce_figures import comparison_figures
    except ImportError:
        return written
    return written + comparison_figures(runs, out_dir)
