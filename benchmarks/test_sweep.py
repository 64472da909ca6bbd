"""A study on two worker processes against the same runs one after another in one process.

Full size: fig1 cut to 50,000 steps, seeds 1-8, no record (about 10 s of work each); tiny:
small_hopper cut to 1,000 steps, seeds 1-4. Stored in extra_info: the serial and parallel
wall times and the speed-up (with and without starting and stopping the LocalCluster), the
fixed cost of a worker (starting the cluster; the first run of each worker, which loads the
plugins) and of a run (building the scene, the pre-flight check, writing the summary: the
task's time beyond the step loop's). Asserted: both give the same state hashes; never a time.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("distributed")

import granflow  # noqa: E402
from granflow.study import Spec, load_spec, local_client, plan  # noqa: E402
from granflow.study.runner import execute  # noqa: E402

WORKERS = 2


def study(tiny: bool) -> Spec:
    scene, steps, seeds = ("small_hopper", 1000, 4) if tiny else ("fig1", 50_000, 8)
    table = {"scene": scene, "steps": steps, "seeds": list(range(1, seeds + 1))}
    return load_spec({"sweep": {"name": f"bench_{scene}", **table}})


def measure(spec: Spec, root: Path) -> dict[str, Any]:
    """Serial runs in this process, then the same runs on a LocalCluster of two workers."""
    tasks = plan(spec)
    t0 = time.perf_counter()
    serial = [execute(task, str(root / "serial")) for task in tasks]
    t1 = time.perf_counter()
    with local_client(WORKERS) as client:
        t2 = time.perf_counter()
        table = granflow.sweep(spec, client=client, out=root / "parallel", quiet=True)
        t3 = time.perf_counter()
    t4 = time.perf_counter()
    rows = table.to_pylist()
    assert [r["state_sha256"] for r in rows] == [s["summary"]["state_sha256"] for s in serial]
    overhead = sorted(r["task_time_s"] - r["wall_time_s"] for r in rows)
    per_run = statistics.median(overhead[:-WORKERS])  # the largest: each worker's first run
    return {
        "runs": len(rows),
        "workers": WORKERS,
        "serial_s": t1 - t0,
        "parallel_s": t4 - t1,
        "parallel_runs_only_s": t3 - t2,
        "speedup": (t1 - t0) / (t4 - t1),
        "speedup_runs_only": (t1 - t0) / (t3 - t2),
        "cluster_start_s": t2 - t1,
        "cluster_stop_s": t4 - t3,
        "first_run_extra_s": [o - per_run for o in overhead[-WORKERS:]],
        "per_run_overhead_s": per_run,
        "mean_run_wall_s": statistics.mean(r["wall_time_s"] for r in rows),
    }


def test_sweep_speedup(benchmark: Any, tiny: bool, tmp_path: Path) -> None:
    result = benchmark.pedantic(measure, (study(tiny), tmp_path), rounds=1, iterations=1)
    benchmark.extra_info.update(result or {})
