"""The paper's scenes as runs: each recorded to MCAP and analysed from its record alone."""

from __future__ import annotations

import copy
import json
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.report import Analysis, analyze
from ..analysis.report import write as write_analysis
from ..io import write_json
from ..plugins import default_manager
from ..record.reader import read_record
from ..scene import Scene
from ..simulation import Simulation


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
