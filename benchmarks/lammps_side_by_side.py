"""granflow and LAMMPS side by side on the same scene, one core each.

Builds the scene once, exports that very state with ``granflow.export.write_lammps`` and
runs both codes in this process: granflow's step loop, then LAMMPS (through its Python
module) on the exported files. Prints the wall time of each run (granflow's step loop and
LAMMPS's ``Loop time``, both without set-up), their ratio, the particle-steps per second
(fairer when the two runs drain differently), the particles left above the outlet, and the
steady discharge rate: a straight-line fit of the particle count against time over the
middle half of the run (where the count is still positive). The +/- is the fit's standard
error; a granular hopper is chaotic, so runs from the same start part after a few thousand
steps and the run-to-run scatter of the rate (several particles/s for fig1, more when an
arch clogs the outlet) is larger than that error.

    python benchmarks/lammps_side_by_side.py                  # fig1, 140,000 steps
    python benchmarks/lammps_side_by_side.py --steps 20000 --delete-every 10 500

LAMMPS is not a dependency of granflow: run this with a Python environment that has both
(``pip install lammps mpich`` beside granflow). Its library needs the environment's
``lib/`` on ``LD_LIBRARY_PATH``; when that is missing the script preloads the MPI library
from there itself. ``pytest benchmarks/lammps_side_by_side.py`` runs a short version under
pytest-benchmark and skips when LAMMPS is not importable.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core for both codes

import argparse  # noqa: E402
import contextlib  # noqa: E402
import ctypes  # noqa: E402
import json  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import asdict, dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402
from types import ModuleType  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

import granflow  # noqa: E402
from granflow.export import Exportable, export_lammps  # noqa: E402
from granflow.triggers import Periodic  # noqa: E402


def load_lammps() -> ModuleType | None:
    """The ``lammps`` Python module with a working library, or None when not installed.

    When the MPI library it links against is not on the loader's path, it is preloaded
    from the environment's ``lib/`` folder.
    """
    try:
        import lammps
    except ImportError:
        return None
    try:
        lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"]).close()
        return lammps
    except OSError:
        pass
    for name in ("libmpi.so.12", "libmpi.so"):
        path = Path(sys.prefix) / "lib" / name
        if path.exists():
            try:
                ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
                lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"]).close()
                return lammps
            except OSError:
                continue
    return None


class CountObserver(granflow.Observer):
    """Records (time, particles in play) every ``every`` steps."""

    def __init__(self, every: int) -> None:
        self.trigger = Periodic(every)
        self.times: list[float] = []
        self.counts: list[int] = []

    def observe(self, simulation: granflow.Simulation) -> None:
        self.times.append(simulation.time)
        self.counts.append(simulation.state.n_alive)


@dataclass
class Rate:
    """A straight-line fit of the particle count against time: rate = -slope."""

    rate: float
    stderr: float
    t_start: float
    t_end: float
    samples: int


def discharge_rate(
    times: np.ndarray, counts: np.ndarray, lo: float = 0.25, hi: float = 0.75
) -> Rate:
    """Fit N(t) linearly on [lo T, hi T] (T the last sample time), keeping only samples
    with N > 0; returns the rate in particles per unit time and its standard error."""
    t = np.asarray(times, float)
    n = np.asarray(counts, float)
    if len(t) < 3:
        return Rate(float("nan"), float("nan"), 0.0, 0.0, len(t))
    span = t[-1]
    keep = (t >= lo * span) & (t <= hi * span) & (n > 0)
    t, n = t[keep], n[keep]
    if len(t) < 3:
        return Rate(float("nan"), float("nan"), lo * span, hi * span, len(t))
    (slope, intercept), cov = np.polyfit(t, n, 1, cov=True)
    return Rate(-float(slope), float(np.sqrt(cov[0, 0])), float(t[0]), float(t[-1]), len(t))


@dataclass
class Result:
    """One code's run."""

    code: str
    wall_time_s: float
    particles_left: int
    rate: Rate
    times: list[float] = field(repr=False)
    counts: list[int] = field(repr=False)
    extra: dict[str, Any] = field(default_factory=dict)

    def particle_steps_per_s(self, dt: float) -> float:
        """Particle-steps per second of wall time, from the sampled count (trapezoid rule):
        a fairer speed measure than the wall time when the two runs drain differently."""
        if len(self.times) < 2 or not self.wall_time_s > 0:
            return float("nan")
        t, n = np.asarray(self.times), np.asarray(self.counts, float)
        return float(np.sum(0.5 * (n[1:] + n[:-1]) * np.diff(t)) / dt / self.wall_time_s)


def run_granflow(sim: granflow.Simulation, steps: int, sample_every: int) -> Result:
    """Run ``sim`` (built with a ``CountObserver``) for ``steps`` steps."""
    counter = next(o for o in sim.observers if isinstance(o, CountObserver))
    sim.run(steps)
    summary = sim.finish()
    times, counts = np.asarray(counter.times), np.asarray(counter.counts)
    return Result(
        "granflow",
        float(summary["wall_time_s"]),
        int(summary["particles_remaining"]),
        discharge_rate(times, counts),
        counter.times,
        counter.counts,
        {"neighbour_rebuilds": summary["neighbour_rebuilds"]},
    )


_THERMO_HEAD = re.compile(r"^\s*Step\s+Time\s+v_particles\s*$")


def parse_lammps_log(text: str) -> dict[str, Any]:
    """Thermo rows (step, time, particles), the loop time, neighbour builds and the
    ``particles_left`` line of a log written by an exported script."""
    rows: list[tuple[int, float, int]] = []
    loop_time = float("nan")
    builds = -1
    left = -1
    in_thermo = False
    for line in text.splitlines():
        if _THERMO_HEAD.match(line):
            in_thermo = True
            continue
        if in_thermo:
            parts = line.split()
            if len(parts) == 3 and parts[0].isdigit():
                rows.append((int(parts[0]), float(parts[1]), int(float(parts[2]))))
                continue
            in_thermo = False
        if line.startswith("Loop time of"):
            loop_time = float(line.split()[3])
        elif line.startswith("Neighbor list builds"):
            builds = int(line.split("=")[1])
        elif line.startswith("particles_left"):
            left = int(line.split()[1])
    return {"rows": rows, "loop_time": loop_time, "builds": builds, "left": left}


def run_lammps(lammps: ModuleType, script: Path) -> Result:
    """Run an exported script in its folder; the wall time is LAMMPS's loop time."""
    log = script.with_suffix(".log")
    with contextlib.chdir(script.parent):
        lmp = lammps.lammps(cmdargs=["-log", log.name, "-screen", "none", "-nocite"])
        try:
            tick = time.perf_counter()
            lmp.file(script.name)
            total = time.perf_counter() - tick
        finally:
            lmp.close()
    parsed = parse_lammps_log(log.read_text())
    times = [r[1] for r in parsed["rows"]]
    counts = [r[2] for r in parsed["rows"]]
    return Result(
        "LAMMPS",
        parsed["loop_time"],
        parsed["left"],
        discharge_rate(np.asarray(times), np.asarray(counts)),
        times,
        counts,
        {"neighbour_builds": parsed["builds"], "script_time_s": total, "log": str(log)},
    )


def side_by_side(
    scene_name: str = "fig1",
    steps: int | None = None,
    sample_every: int = 1000,
    delete_every: list[int | None] | None = None,
    kn_tolerance: float = 0.0025,
    out_dir: Path | None = None,
    overrides: list[str] | None = None,
    with_granflow: bool = True,
    log: Any = print,
) -> tuple[dict[str, Any], list[Result]]:
    """Run granflow and LAMMPS (once per ``delete_every`` value, default 500; None: the
    outlet's own interval) on the same start; returns the run's description and the
    results. LAMMPS's ``fix evaporate`` forces a neighbour-list rebuild each time it runs,
    and particles below the outlet only fall, so a long interval changes nothing but speed."""
    lammps = load_lammps()
    if lammps is None:
        raise RuntimeError("LAMMPS is not importable here (pip install lammps mpich)")
    loaded = granflow.load_scene(scene_name, overrides)
    scene = granflow.Scene({k: v for k, v in loaded.data.items() if k != "observers"})
    steps = scene.steps if steps is None else steps
    sample_every = max(1, min(sample_every, steps))
    counter = CountObserver(sample_every)
    sim = granflow.Simulation(scene, observers=[counter])
    out = Path(tempfile.mkdtemp(prefix="lammps-side-by-side-")) if out_dir is None else out_dir
    exports = []
    for every in [500] if delete_every is None else delete_every:
        info = export_lammps(
            Exportable.of(sim),
            out / f"delete_{every or 'outlet'}",
            steps,
            kn_tolerance=kn_tolerance,
            delete_every=every,
            thermo_every=sample_every,
        )
        exports.append((every, info))
    info0 = exports[0][1]
    meta = {
        "scene": scene.name,
        "steps": steps,
        "dt": scene.dt,
        "particles": int(sim.state.n_alive),
        "wall_discs": int(sim.state.n_walls),
        "lammps_version": _lammps_version(lammps),
        "atom_types": len(info0.types.types),
        "hertz_error": info0.types.hertz_error,
        "out_dir": str(out),
    }
    results = []
    if with_granflow:
        log(f"granflow: {steps} steps of {scene.name} ...")
        results.append(run_granflow(sim, steps, sample_every))
    for every, info in exports:
        log(f"LAMMPS (delete every {every or 'outlet'}): {steps} steps ...")
        result = run_lammps(lammps, info.script)
        result.code = f"LAMMPS, delete every {every or _outlet_every(sim)}"
        results.append(result)
    return meta, results


def _lammps_version(lammps: ModuleType) -> int:
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        return int(lmp.version())
    finally:
        lmp.close()


def _outlet_every(sim: granflow.Simulation) -> str:
    every = [str(getattr(src, "every", "?")) for src in sim.sources]
    return "/".join(every) or "-"


def table(meta: dict[str, Any], results: list[Result]) -> str:
    """The comparison as a text table; times are relative to the first row."""
    ref = results[0] if results else None
    dt = float(meta["dt"])
    lines = [
        f"scene {meta['scene']}: {meta['particles']} particles, {meta['wall_discs']} wall "
        f"discs, {meta['steps']} steps of {meta['dt']} s, one core; LAMMPS "
        f"{meta['lammps_version']} with {meta['atom_types']} atom types (Hertz force within "
        f"{100 * meta['hertz_error']:.2g} %)",
        f"{'code':26s} {'wall [s]':>9s} {'ratio':>6s} {'Mpart-steps/s':>13s} {'ratio':>6s} "
        f"{'left':>5s} {'discharge rate [1/s]':>21s}  fit window [s]",
    ]
    for r in results:
        rate = f"{r.rate.rate:.2f} +/- {r.rate.stderr:.2f}"
        speed = r.particle_steps_per_s(dt)
        ref_speed = ref.particle_steps_per_s(dt) if ref is not None else float("nan")
        lines.append(
            f"{r.code:26s} {r.wall_time_s:9.2f} {r.wall_time_s / ref.wall_time_s:6.2f} "
            f"{speed / 1e6:13.3f} {speed / ref_speed:6.2f} {r.particles_left:5d} {rate:>21s}"
            f"  [{r.rate.t_start:.1f}, {r.rate.t_end:.1f}]"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line: run both codes and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="fig1", help="built-in name or TOML path")
    parser.add_argument("--steps", type=int, help="steps (default: the scene's)")
    parser.add_argument("--sample-every", type=int, default=1000, help="count sampling")
    parser.add_argument(
        "--delete-every",
        type=int,
        nargs="+",
        help="LAMMPS outlet interval(s) in steps, one LAMMPS run each (default: 500); "
        "0 means the outlet's own interval",
    )
    parser.add_argument("--kn-tolerance", type=float, default=0.0025)
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument("--out", type=Path, help="folder for the LAMMPS files")
    parser.add_argument("--json", type=Path, help="also write the results here")
    parser.add_argument("--no-granflow", action="store_true", help="run LAMMPS only")
    args = parser.parse_args(argv)
    delete_every = [e or None for e in (args.delete_every or [500])]
    meta, results = side_by_side(
        args.scene,
        args.steps,
        args.sample_every,
        delete_every,
        args.kn_tolerance,
        args.out,
        args.overrides,
        not args.no_granflow,
        log=lambda msg: print(msg, file=sys.stderr, flush=True),
    )
    print(table(meta, results))
    if args.json is not None:
        args.json.write_text(
            json.dumps({"meta": meta, "results": [asdict(r) for r in results]}, indent=2)
        )
    return 0


def test_lammps_side_by_side(benchmark: Any, tiny: bool, tmp_path: Path) -> None:
    """The side-by-side run: fig1 at full length, or the small hopper for 3,000 steps
    with ``--bench-size tiny``; skips without LAMMPS. Run it by path:
    ``pytest benchmarks/lammps_side_by_side.py``."""
    import pytest

    if load_lammps() is None:
        pytest.skip("LAMMPS is not importable")
    kwargs: dict[str, Any] = {"out_dir": tmp_path, "log": lambda msg: None}
    if tiny:
        kwargs.update(scene_name="small_hopper", steps=3000, sample_every=100)
    meta, results = benchmark.pedantic(side_by_side, kwargs=kwargs, rounds=1, iterations=1)
    text = table(meta, results)
    print(text)
    benchmark.extra_info["table"] = text
    for r in results:
        benchmark.extra_info[r.code] = {
            "wall_time_s": r.wall_time_s,
            "particles_left": r.particles_left,
            "discharge_rate": r.rate.rate,
        }
    assert len(results) == 2 and all(r.wall_time_s > 0 for r in results)
    if tiny:  # nothing reaches the outlet in 3,000 steps
        assert results[0].particles_left == results[1].particles_left == meta["particles"]


if __name__ == "__main__":
    sys.exit(main())
