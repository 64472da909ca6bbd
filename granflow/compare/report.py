"""What ``granflow compare`` writes: the table (``compare.parquet``, ``compare.csv``), what
produced it (``compare.json``), the report (``pareto.md``) and the figure (``pareto.png``),
each atomically; and the Pareto front as a text table for the terminal."""

from __future__ import annotations

import datetime
import importlib.util
import math
import os
import platform
import sys
from pathlib import Path
from typing import Any

from ..bits import platform_key
from ..io import atomic_write, write_json
from .plan import REFINE, Comparison
from .results import describe

COLUMNS = ("case", "model", "integrator", "dt", "dtype", "error", "cost")


def _fmt(x: Any, spec: str = ".3g") -> str:
    if isinstance(x, float) and not math.isfinite(x):
        return "—"
    return format(x, spec) if isinstance(x, float) else str(x)


def front_table(table: list[dict[str, Any]]) -> list[str]:
    """The Pareto front of every case, cheapest first, as markdown table lines."""
    lines = [
        "| case | model | integrator | dt | dtype | error | µs / particle-step | "
        "closed-form error |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for case in dict.fromkeys(r["case"] for r in table):
        front = sorted((r for r in table if r["case"] == case and r["front"]), key=_cost)
        for r in front:
            lines.append(
                f"| {case} | {r['model']} | {r['integrator']} | {r['dt']:g} | {r['dtype']} | "
                f"{_fmt(r['error'], '.2e')} | {_fmt(1e6 * r['cost'])} | "
                f"{_fmt(r['closed_form_error'], '.2e')} |"
            )
    return lines


def _cost(row: dict[str, Any]) -> float:
    return float(row["cost"])


def all_rows(table: list[dict[str, Any]]) -> list[str]:
    """Every row, as markdown table lines: the value, its noise and the reference's."""
    lines = [
        "| case | model | integrator | dt | dtype | value ± noise | converged ± noise | "
        "error | closed form | closed-form error | µs / particle-step | status |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in table:
        name = f"**{r['model']}**" if r["front"] else r["model"]
        lines.append(
            f"| {r['case']} | {name} | {r['integrator']} | {r['dt']:g} | {r['dtype']} | "
            f"{_fmt(r['value'], '.5g')} ± {_fmt(r['noise'], '.2g')} | "
            f"{_fmt(r['reference'], '.5g')} ± {_fmt(r['reference_noise'], '.2g')} | "
            f"{_fmt(r['error'], '.2e')} | {_fmt(r['closed_form'], '.5g')} | "
            f"{_fmt(r['closed_form_error'], '.2e')} | {_fmt(1e6 * r['cost'])} | "
            f"{r['status'].split(':')[0]} |"
        )
    return lines


def meta(comparison: Comparison, command: str) -> dict[str, Any]:
    """What produced the table: the command, the grid, the sizes, the machine, the date."""
    return {
        "command": command,
        "date": datetime.date.today().isoformat(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "platform": platform_key(),
        "models": {m.name: {"source": m.source, "forces": m.forces} for m in comparison.models},
        "integrators": comparison.integrators,
        "dts": comparison.dts,
        "dtypes": comparison.dtypes,
        "reference_dt": comparison.reference_dt,
        "refine": REFINE,
        "size": comparison.size,
        "cases": describe(comparison.size, comparison.reference_dt),
    }


def markdown(table: list[dict[str, Any]], info: dict[str, Any]) -> str:
    """``pareto.md``: how it was made, what each case is, the fronts, then every row."""
    cases = "\n".join(f"- **{k}**: {v}." for k, v in info["cases"].items())
    models = "\n".join(
        f"- `{name}` ({m['source']}): "
        + ", ".join(f"{law} {params}" for law, params in m["forces"].items())
        for name, m in info["models"].items()
    )
    return "\n".join(
        [
            "# Speed against accuracy",
            "",
            f"Written by `{info['command']}` on {info['date']} ({info['machine']}, "
            f"{info['platform']}); costs are one core's wall time per particle-step in that "
            "run, to be compared within it only.",
            "",
            "Error: each quantity against the model's own converged run (the first "
            f"integrator, float64, at the finest dt / {info['refine']}): |Δe| for the "
            "restitution, the relative difference for the rest; closed-form error: against "
            "the exact answer where a plugin knows one. Noise: the standard error of a "
            "hopper quantity within its run; an error below the noise is not resolved.",
            "",
            cases,
            "",
            "Models:",
            "",
            models,
            "",
            "![error against cost, each case's Pareto front marked](pareto.png)",
            "",
            "## The Pareto fronts",
            "",
            *front_table(table),
            "",
            "## Every case (**bold**: on its case's front)",
            "",
            *all_rows(table),
            "",
        ]
    )


def write_outputs(
    out: Path, table: list[dict[str, Any]], comparison: Comparison, command: str
) -> list[Path]:
    """Write every output into ``out``; the figure only with matplotlib (without it a
    figure of an earlier comparison is removed, never left beside new numbers)."""
    from ..study.table import to_table, write_table

    out.mkdir(parents=True, exist_ok=True)
    info = meta(comparison, command)
    written = write_table(to_table(table), out, "compare")
    write_json(out / "compare.json", info)
    text = markdown(table, info).encode("utf-8")
    atomic_write(out / "pareto.md", lambda handle: handle.write(text))
    written += [out / "compare.json", out / "pareto.md"]
    figure = out / "pareto.png"
    if importlib.util.find_spec("matplotlib") is not None:
        from ..plotting.compare import pareto_figure

        pareto_figure(table, figure)
        written.append(figure)
    else:
        figure.unlink(missing_ok=True)
        print(
            "granflow: warning: no matplotlib (the plot extra): pareto.png left out",
            file=sys.stderr,
        )
    return written
