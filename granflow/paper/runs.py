"""The paper's scenes as ensembles: each claim's runs over several seeds, run as studies on
the sweep engine (both cores by default, or a cluster), each run recorded to MCAP and
analysed from its record alone."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..inputs import read_npz
from ..study.runner import ARRAYS, read_run, run_dir
from ..study.spec import Spec, load_spec

JAM_AFTER = 10.0  # s without a discharge that ends a run as jammed (refill cannot clear it)
QUICK_STEPS = 3000  # a quick reproduce: checks the pipeline, not the physics
QUICK_SEEDS = 2


@dataclass(frozen=True)
class Ensemble:
    """One claim's runs: a built-in scene with overrides (``set``) and removed tables
    (``unset``), over ``seeds``, for ``seconds`` of simulated time (the scene's own steps
    when None). Every run carries the paper's density probe and the clog controller, which
    ends a jammed run."""

    label: str
    scene: str
    seeds: tuple[int, ...] = (1, 2, 3, 4)
    set: dict[str, Any] = field(default_factory=dict)
    unset: tuple[str, ...] = ()
    seconds: float | None = None
    remaining_at: tuple[int, ...] = ()
    frames_every: int = 500  # MCAP particle frames: the analysis needs a few per second
    notes: str = ""

    def spec(self, quick: bool = False) -> Spec:
        """The study that runs this ensemble (``quick``: 3,000 steps and two seeds)."""
        watched = {
            "observers.density": {"top": 60.0},
            "controllers.clogs": {"stop_after": JAM_AFTER},
            "observers.mcap": {"frames_every": self.frames_every, "checkpoint_every": 50_000},
        }
        quick_unset = ("observers.snapshots",) if quick else ()  # its steps lie beyond
        return Spec(
            name=self.label,
            scene=self.scene,
            seeds=self.seeds[:QUICK_SEEDS] if quick else self.seeds,
            steps=QUICK_STEPS if quick else None,
            seconds=None if quick else self.seconds,
            record=("mcap",),
            analyze=True,
            remaining_at=() if quick else self.remaining_at,
            description=self.notes,
            fixed={**watched, **self.set},  # an ensemble's own set refines these
            unset=self.unset + quick_unset,
        )

    def command(self) -> str:
        """The ``granflow run`` command of one of its runs (without the observers and the
        clog controller)."""
        parts = ["granflow run", self.scene]
        parts += [f"--set {k}={json.dumps(v)}" for k, v in self.set.items()]
        parts += [f"--unset {key}" for key in self.unset]
        if self.seconds is not None:
            parts.append(f"--steps {self.steps_at(2e-4)}")
        parts.append(f"--seed N (N = {', '.join(map(str, self.seeds))})")
        return " ".join(parts)

    def steps_at(self, dt: float) -> int:
        """Steps of a run of ``seconds`` at the scene's dt."""
        dt = float(self.set.get("scene.dt", dt))
        return max(1, round((self.seconds or 0.0) / dt))


VARIANT_SECONDS = 60.0


def _dt_ensemble(label: str, dt: float) -> Ensemble:
    """fig3 at another dt for 60 s, its density window kept at the paper's 100 x 2e-4 s =
    0.02 s, so that the measurement's filter stays the same and only the dynamics could
    change."""
    n_avg = round(100 * 2e-4 / dt)
    return Ensemble(
        label,
        "fig3",
        set={"scene.dt": dt, "observers.density.n_avg": n_avg},
        seconds=VARIANT_SECONDS,
        notes=f"dt = {dt:g}, density windows of {n_avg} steps",
    )


SPECTRUM_SECONDS = 340.0  # a steady probe series of about 335 s: one decade below transit
ENSEMBLES = [
    Ensemble("fig1", "fig1", seeds=tuple(range(1, 9)), remaining_at=(100_000,)),
    Ensemble(
        "fig1_rotation",
        "fig1",
        seeds=tuple(range(1, 9)),
        set={"rotation.inertia": "sphere"},
        remaining_at=(100_000,),
        notes="fig1 with rotation (spheres' inertia), against fig1 without: the paper's "
        "'omission of the rotational degree of freedom'",
    ),
    Ensemble("fig2", "fig2"),
    Ensemble(
        "fig3",
        "fig3",
        seeds=tuple(range(1, 11)),  # about half jam within 340 s: ten give four or more
        seconds=SPECTRUM_SECONDS,
        frames_every=5000,
        notes="refilled; long enough for one decade of spectrum below the transit frequency",
    ),
    Ensemble(
        "fig3_no_friction",
        "fig3",
        set={"forces.viscous_shear.gamma_s": 10.0},
        unset=("forces.cundall",),
        seconds=VARIANT_SECONDS,
        notes="no static friction, gamma_s = 10 << gamma = 500",
    ),
    Ensemble(
        "fig3_smooth_walls",
        "fig3",
        set={"walls.diameters": [0.6]},
        seconds=VARIANT_SECONDS,
        notes="one wall-disc diameter: smooth walls",
    ),
    Ensemble(
        "fig3_frictionless_walls",
        "fig3",
        set={"walls.friction": False},
        seconds=VARIANT_SECONDS,
        notes="no tangential force against the walls",
    ),
    _dt_ensemble("fig3_dt1e-4", 1e-4),
    _dt_ensemble("fig3_dt4e-4", 4e-4),
    Ensemble(
        "fig3_60s",
        "fig3",
        seconds=VARIANT_SECONDS,
        notes="fig3 itself for the variants' 60 s: their reference at an equal duration",
    ),
    Ensemble(
        "fig3_equal_sizes",
        "fig3",
        set={"particles.width": 0.0},
        seconds=VARIANT_SECONDS,
        notes="particles of equal size (w = 0)",
    ),
    Ensemble(
        "fig3_large_outlet",
        "fig3",
        set={"hopper.outlet": 12.0},
        seconds=VARIANT_SECONDS,
        notes="D = 12 d0, the largest outlet whose rate the refill does not cap",
    ),
    Ensemble(
        "fig3_rotation",
        "fig3",
        set={"rotation.inertia": "sphere"},
        seconds=SPECTRUM_SECONDS,
        frames_every=5000,
        notes="fig3 with rotation (spheres' inertia), as long as fig3 for the spectrum's low "
        "band and the jams",
    ),
    Ensemble("fig4", "fig4"),
    Ensemble(
        "fig4_no_friction",
        "fig4",
        set={"forces.cundall.mu": 0.0},
        notes="fig4 without static friction (mu = 0), at the same fill",
    ),
    Ensemble(
        "fig4_rotation",
        "fig4",
        set={"rotation.inertia": "sphere"},
        notes="fig4 with rotation (spheres' inertia)",
    ),
]
# built-in studies whose tables the claims read
STUDIES = ("waves", "beverloo", "clogging", "unknowns")


def quick_study(spec: Spec) -> Spec:
    """A built-in study cut for a quick reproduce: 3,000 steps, two seeds, the first two
    values of each grid key and the first two labels of each variant."""
    return dataclasses.replace(
        spec,
        steps=QUICK_STEPS,
        seconds=None,
        seeds=spec.seeds[:QUICK_SEEDS],
        grid={key: values[:2] for key, values in spec.grid.items()},
        variants={name: dict(list(labels.items())[:2]) for name, labels in spec.variants.items()},
        remaining_at=(),
    )


def labels() -> list[str]:
    """Every name ``reproduce --only`` takes: the ensembles, then the studies."""
    return [e.label for e in ENSEMBLES] + list(STUDIES)


def studies(quick: bool = False, only: list[str] | None = None) -> list[Spec]:
    """The studies of a reproduce, in ``labels()`` order (those named in ``only``)."""
    chosen = [e.spec(quick) for e in ENSEMBLES if only is None or e.label in only]
    for name in STUDIES:
        if only is None or name in only:
            spec = load_spec(name)
            chosen.append(quick_study(spec) if quick else spec)
    return chosen


@dataclass
class RunResult:
    """An ensemble's results: every run (seed, key, status, and its ``summary`` and
    ``analysis`` as written), and the first finished seed's run as the representative one
    the figures draw (its folder, analysis and arrays)."""

    ensemble: Ensemble
    runs: list[dict[str, Any]]
    run_dir: Path
    results: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def ok(self) -> list[dict[str, Any]]:
        """The runs that finished and were analysed."""
        return [r for r in self.runs if r["status"] == "ok" and "analysis" in r]

    def values(self, part: str, key: str, runs: list[dict[str, Any]] | None = None) -> list[Any]:
        """``key`` of each finished run's ``part`` ("summary" or "analysis"), None where
        absent."""
        return [r[part].get(key) for r in (self.ok if runs is None else runs)]

    def arrays_of(self, run: dict[str, Any]) -> dict[str, np.ndarray]:
        """One run's analysis arrays."""
        return _arrays(self.run_dir.parent / run["key"])


def _arrays(folder: Path) -> dict[str, np.ndarray]:
    """A run's analysis arrays ({} before its analysis); a damaged file is one line."""
    path = folder / ARRAYS
    if not path.exists():
        return {}
    return read_npz(path, "--runs")


def result_of(ensemble: Ensemble, table: Any, root: Path) -> RunResult:
    """An ensemble's RunResult from its study table and folder."""
    runs = [
        {"seed": r["seed"], "key": r["key"], "status": r["status"]}
        | read_run(run_dir(root, r["key"]))
        for r in sorted(table.to_pylist(), key=lambda r: r["seed"])
    ]
    first = next((r for r in runs if r["status"] == "ok" and "analysis" in r), runs[0])
    folder = run_dir(root, first["key"])
    return RunResult(ensemble, runs, folder, first.get("analysis", {}), _arrays(folder))


@dataclass
class Reproduction:
    """What a reproduce ran: each ensemble's RunResult and each study's folder."""

    ensembles: dict[str, RunResult]
    studies: dict[str, Path]


def run_all(
    runs_dir: Path,
    quick: bool = False,
    only: list[str] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    quiet: bool = False,
) -> Reproduction:
    """Every ensemble and study (or those named in ``only``) as one batch on the sweep
    engine, each in ``runs_dir/LABEL``; runs finished there before are not run again."""
    from ..study import sweep_many

    specs = studies(quick, only)
    roots = [Path(runs_dir) / spec.name for spec in specs]
    tables = sweep_many(
        list(zip(specs, roots, strict=True)), workers=workers, scheduler=scheduler, quiet=quiet
    )
    by_label = {e.label: e for e in ENSEMBLES}
    done = Reproduction({}, {})
    for spec, root, table in zip(specs, roots, tables, strict=True):
        if spec.name in by_label:
            done.ensembles[spec.name] = result_of(by_label[spec.name], table, root)
        else:
            done.studies[spec.name] = root
    return done
