"""Running a study on Dask: an embedded LocalCluster by default, or any existing cluster.

Only the runs not yet done are submitted (``client.map(..., retries=K, pure=False)``, one
task per run key); results are gathered with ``as_completed``, then the tables are rebuilt
from the run folders, so every run is one row however often the study was interrupted.
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import SceneError
from ..io import write_json
from ..outputs import check_writable_folder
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
def _client(
    client: Any, scheduler: str | None, workers: int | None, retries: int
) -> Iterator[tuple[Any, bool]]:
    """The client to use and whether its cluster is one started here."""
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


def _submit(client: Any, tasks: list[dict[str, Any]], root: Path, retries: int) -> Any:
    """One Dask task per run, named by the run's key, retried ``retries`` times."""
    return client.map(
        execute,
        tasks,
        root=str(root),
        key=[f"granflow-run-{t['key']}" for t in tasks],
        retries=retries,
        pure=False,
    )


def _gather(client: Any, tasks: list[dict[str, Any]], root: Path, retries: int, quiet: bool):
    """Run ``tasks`` and return the files of each by key; a lost task's message as 'lost'."""
    from distributed import as_completed

    progress = SweepProgress(len(tasks), enabled=not quiet and sys.stderr.isatty())
    futures = _submit(client, tasks, root, retries)
    by_future = {f.key: t["key"] for f, t in zip(futures, tasks, strict=True)}
    files: dict[str, dict[str, Any]] = {}
    for future in as_completed(futures):
        key = by_future[future.key]
        if future.status == "finished":
            files[key] = future.result()
        else:
            files[key] = {"lost": f"worker lost: {_exception_line(future)}"}
        progress.update(failed="summary" not in files[key] or "error" in files[key])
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
    tasks = plan(spec)  # raises SceneError before anything is written
    root = Path(out) if out is not None else Path("runs") / "sweeps" / spec.name
    check_writable_folder(root)
    todo = [t for t in tasks if not is_done(run_dir(root, t["key"]), t["analyze"])]
    files: dict[str, dict[str, Any]] = {}
    connect = _client(client, scheduler, workers, retries) if todo else _no_client()
    with connect as (active, local):  # connected before anything is written
        root.mkdir(parents=True, exist_ok=True)
        write_json(root / "sweep.json", _description(spec, tasks))
        if todo:
            _announce(active, quiet, local)
            files = _gather(active, todo, root, retries, quiet)
    rows = [row(t, files.get(t["key"]) or read_run(run_dir(root, t["key"]))) for t in tasks]
    table = to_table(rows)
    write_table(table, root, "results")
    write_table(aggregate(table, spec.columns), root, "aggregate")
    return table


def _announce(client: Any, quiet: bool, local: bool) -> None:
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
