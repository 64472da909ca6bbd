"""The paper's claims, each checked against the runs: a table (``results.md``), the numbers
(``results.json``) and the comparison figures."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..io import write_json
from ..record.jsonable import jsonable
from .runs import RunResult

PAPER_SLOPE = (-2.7, 0.2)  # Fig. 3: the probe spectrum's slope
PAPER_FIG4_REMAINING = 314  # Fig. 4: particles left at theta = 150 degrees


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
            "2. 1/f^alpha spectrum 6 d0 above the outlet with refill, slope "
            f"{PAPER_SLOPE[0]} ± {PAPER_SLOPE[1]} (Fig. 3)",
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
        from ..plotting.paper import comparison_figures
    except ImportError:
        return written
    return written + comparison_figures(runs, out_dir)
