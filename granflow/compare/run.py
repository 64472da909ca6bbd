"""``compare``: resolve the models, check everything, run every case on the sweep engine's
Dask cluster, and write the table, the figure and the report (nothing before every input is
checked, everything atomically at the end)."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

from ..outputs import check_writable_folder
from ..plugins import PluginManager, default_manager
from .cases import SPEED
from .closed_form import ClosedForm, closed_form
from .models import resolve
from .plan import DEFAULTS, Comparison, run_task
from .report import write_outputs
from .results import M_EFF, rows


def plan(
    models: list[str],
    integrators: list[str] | None = None,
    dts: list[float] | None = None,
    dtypes: list[str] | None = None,
    quick: bool = False,
    plugins: PluginManager | None = None,
) -> Comparison:
    """The comparison of ``models`` (names or model files) on the grid given, or on the
    defaults (``plan.DEFAULTS``, smaller with ``quick``); every input checked."""
    plugins = plugins or default_manager()
    defaults = DEFAULTS["quick" if quick else "full"]
    comparison = Comparison(
        [resolve(m, plugins) for m in models],
        list(integrators or defaults["integrators"]),
        [float(dt) for dt in (dts or defaults["dts"])],
        list(dtypes or ["float64"]),
        quick,
    )
    comparison.check(plugins)
    return comparison


def compare(
    comparison: Comparison,
    out: Path,
    workers: int | None = None,
    scheduler: str | None = None,
    quiet: bool = False,
    command: str = "",
    plugins: PluginManager | None = None,
) -> list[dict[str, Any]]:
    """Run ``comparison`` on Dask (a LocalCluster of ``workers`` processes on 127.0.0.1, or
    the scheduler at ``scheduler``) and write ``out``'s compare.parquet, compare.csv,
    compare.json, pareto.md and pareto.png; returns the rows."""
    plugins = plugins or default_manager()
    check_writable_folder(out)
    forms: dict[str, ClosedForm | None] = {
        m.name: closed_form(plugins, m.force_laws(plugins), M_EFF, SPEED) for m in comparison.models
    }
    tasks = comparison.tasks()
    results = _run(tasks, workers, scheduler, quiet)
    table = rows(tasks, results, forms)
    write_outputs(out, table, comparison, command)
    return table


def _run(
    tasks: list[dict[str, Any]], workers: int | None, scheduler: str | None, quiet: bool
) -> dict[str, dict[str, Any]]:
    """Every task's result by key, the tasks run on the cluster (retried twice if a worker
    is lost), a progress line on stderr unless ``quiet``."""
    from distributed import as_completed

    from ..study.engine import announce, connect
    from ..study.progress import SweepProgress
    from ..study.runner import one_line

    results: dict[str, dict[str, Any]] = {}
    with connect(None, scheduler, workers, 2) as (client, local):
        announce(client, quiet, local)
        progress = SweepProgress(
            len(tasks), enabled=not quiet, lines=not sys.stderr.isatty(), what="compare"
        )
        futures = client.map(run_task, tasks, key=[t["key"] for t in tasks], retries=2, pure=False)
        for future in as_completed(futures):
            if future.status == "finished":
                result = future.result()
            else:  # lost past its retries: a row that says so
                lost = f"lost: {one_line(future.exception())}"
                result = {"values": {}, "noise": {}, "cost": math.nan, "status": lost}
            results[future.key] = result
            progress.update(failed=result["status"] != "ok")
            future.release()
        progress.close()
    return results
