"""Running studies on Dask: an embedded LocalCluster by default, or any existing cluster.

Only the runs not yet done are submitted (``client.map(..., retries=K, pure=False)``, one
task per run key, the longest first); results are gathered with ``as_completed``, then the
tables are rebuilt from the run folders, so every run is one row however often the study
was interrupted.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import logging
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import SceneError
from ..io import write_json
from ..outputs import check_not_a_run, check_writable_folder, default_folder
from .plan import plan
from .progress import SweepProgress
from .runner import execute, is_done, read_run, run_dir
from .spec import Spec, load_spec
from .table import aggregate, row, to_table, write_table


@contextlib.contextmanager
def local_client(workers: int | None = None, retries: int = 2) -> Iterator[Any]:
    """A Client on a LocalCluster bound to 127.0.0.1: one single-threaded worker process per
    core (or ``workers``), stopped on exit."""
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.ERROR,
        )
    with cluster, Client(cluster) as client:
        yield client


@contextlib.contextmanager
def connect(
    client: Any, scheduler: str | None, workers: int | None, retries: int
) -> Iterator[tuple[Any, bool]]:
    """The client to use (``client``; else one connected to ``scheduler``; else one on a
    LocalCluster of ``workers`` started here) and whether its cluster is one started here."""
    if client is not None:
        yield client, False
    elif scheduler is not None:
        from distributed import Client

        try:
            remote = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SceneError("--scheduler", scheduler, f"cannot connect: {exc}") from None
        with remote:
            yield remote, False
    else:
        with local_client(workers, retries) as own:
            yield own, True


@contextlib.contextmanager
def _no_client() -> Iterator[tuple[Any, bool]]:
    """No cluster: every run is done already."""
    yield None, False


Job = tuple[dict[str, Any], Path]  # a planned run and the study folder it belongs to


def _job_name(job: Job) -> str:
    """The Dask key of a run: its study folder and its content key (one run may belong to
    two studies, each with its own copy)."""
    task, root = job
    folder = hashlib.sha256(str(root.resolve()).encode()).hexdigest()[:8]
    return f"granflow-run-{task['key']}-{folder}"


def _cost(task: dict[str, Any]) -> float:
    """A run's relative cost, to start the longest first: steps times particles."""
    return float(task["steps"]) * float(task["scene"].get("particles", {}).get("count", 1))


def _gather(client: Any, jobs: list[Job], retries: int, quiet: bool) -> dict[str, dict[str, Any]]:
    """Run ``jobs`` (one Dask task each, retried ``retries`` times) and return the files of
    each by job name; a lost task's message as 'lost'."""
    from distributed import as_completed

    progress = SweepProgress(len(jobs), enabled=not quiet, lines=not sys.stderr.isatty())
    names = [_job_name(j) for j in jobs]
    futures = client.map(
        execute,
        [task for task, _ in jobs],
        [str(root) for _, root in jobs],
        key=names,
        retries=retries,
        pure=False,
    )
    files: dict[str, dict[str, Any]] = {}
    for future in as_completed(futures):
        if future.status == "finished":
            files[future.key] = future.result()
        else:
            files[future.key] = {"lost": f"worker lost: {_exception_line(future)}"}
        progress.update(failed="summary" not in files[future.key] or "error" in files[future.key])
        future.release()
    progress.close()
    return files


def _exception_line(future: Any) -> str:
    from .runner import one_line

    try:
        return one_line(future.exception())
    except Exception as exc:  # noqa: BLE001 - the message of a lost task, whatever it is
        return one_line(exc)


def sweep(
    spec: str | Path | dict[str, Any] | Spec,
    client: Any = None,
    out: str | Path | None = None,
    workers: int | None = None,
    retries: int = 2,
    quiet: bool = False,
    scheduler: str | None = None,
) -> Any:
    """Run a study (a built-in name, a TOML path, a dict or a Spec) and return its results
    table (a ``pyarrow.Table``, one row per run), written with the aggregate under ``out``
    (default ``runs/sweeps/NAME``). Runs already done there are not run again. Without
    ``client`` the runs go to the Dask scheduler at ``scheduler``, or to a LocalCluster of
    ``workers`` processes started and stopped here."""
    spec = load_spec(spec)
    root = Path(out) if out is not None else default_folder("runs/sweeps", spec.name, "sweep.name")
    return sweep_many([(spec, root)], client, workers, retries, quiet, scheduler)[0]


def sweep_many(
    studies: list[tuple[str | Path | dict[str, Any] | Spec, str | Path]],
    client: Any = None,
    workers: int | None = None,
    retries: int = 2,
    quiet: bool = False,
    scheduler: str | None = None,
) -> list[Any]:
    """Several studies, each ``(spec, folder)``, as one batch of runs on one cluster, the
    longest first so that no core idles at the end; returns each study's table. Every
    spec is planned (and refused) before anything is written."""
    planned = []
    for source, folder in studies:
        spec = load_spec(source)
        planned.append((spec, Path(folder), plan(spec)))  # raises SceneError up front
    for _, root, _ in planned:
        check_writable_folder(root)
        check_not_a_run(root)
    todo = [
        (task, root)
        for _, root, tasks in planned
        for task in tasks
        if not is_done(run_dir(root, task["key"]), task["analyze"])
    ]
    todo.sort(key=lambda job: _cost(job[0]), reverse=True)
    files: dict[str, dict[str, Any]] = {}
    ready = connect(client, scheduler, workers, retries) if todo else _no_client()
    with ready as (active, local):  # connected before anything is written
        for spec, root, tasks in planned:
            root.mkdir(parents=True, exist_ok=True)
            write_json(root / "sweep.json", _description(spec, tasks))
        if todo:
            announce(active, quiet, local)
            files = _gather(active, todo, retries, quiet)
    tables = []
    for spec, root, tasks in planned:
        rows = [
            row(t, files.get(_job_name((t, root))) or read_run(run_dir(root, t["key"])))
            for t in tasks
        ]
        table = to_table(rows)
        write_table(table, root, "results")
        write_table(aggregate(table, spec.columns), root, "aggregate")
        tables.append(table)
    return tables


def announce(client: Any, quiet: bool, local: bool) -> None:
    """Say where the dashboard is, when there is one (a local one needs bokeh)."""
    if quiet or (local and importlib.util.find_spec("bokeh") is None):
        return
    if "dashboard" in client.scheduler_info().get("services", {}):
        print(f"granflow: Dask dashboard at {client.dashboard_link}", file=sys.stderr)


def _description(spec: Spec, tasks: list[dict[str, Any]]) -> dict[str, Any]:
    """What ``sweep.json`` holds: the study and its grid columns, for plots read later."""
    first = tasks[0]["scene"]["scene"] if tasks else {}
    return {
        "name": spec.name,
        "description": spec.description,
        "scene": spec.scene,
        "columns": spec.columns,
        "seeds": list(spec.seeds),
        "runs": len(tasks),
        "gravity": first.get("gravity", 10.0),
        "analyze": spec.analyze,
    }
