"""What one step asks of numpy: calls, new arrays, bytes moved, and the machine's limit.

    python benchmarks/step_census.py                       # fig1, fig1_10k, pile_100k
    python benchmarks/step_census.py --scene fig1 --steps 200 --markdown

For each scene (observers left out) it runs ``--warmup`` steps (by default 30,000 for fig1
and fig1_10k, whose particles placed at random have landed by then, 200 for pile_100k),
times ``--steps`` steps, then counts ``--steps`` more with the state's arrays viewed as
``Counted``, an ndarray subclass whose ``__array_ufunc__`` and ``__getitem__`` count every
ufunc call (operators included), every fancy-index gather and
every new array they return, with the bytes each reads and writes; the sparse scatter is
counted by its own sizes (values, indices, pointers, result). Bytes moved are a streaming
count: what a step would move between memory and the core if nothing stayed in a cache.

The machine's limit is measured on arrays of 32 MiB (far beyond the caches): the copy
bandwidth (``np.copyto``, read + write) and the bandwidth of a random gather of the same
size (``np.take`` with shuffled indices, counting the values and indices read and the
values written). A step that moves B bytes per particle-step cannot run faster than
bandwidth / B particle-steps/s; the timed throughput (a separate run of the same steps
with plain arrays, no counting) is given as a fraction of that bound.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from typing import Any

import numpy as np

import granflow
from granflow import contacts, neighbours, scatter, simulation
from granflow import state as state_module

CALLS: Counter[str] = Counter()
TOTALS: Counter[str] = Counter()


def _plain(x: Any) -> Any:
    return x.view(np.ndarray) if isinstance(x, Counted) else x


def _nbytes(x: Any) -> int:
    return x.nbytes if isinstance(x, np.ndarray) else 0


class Counted(np.ndarray):
    """An ndarray that counts what numpy does with it (see the module docstring)."""

    def __array_ufunc__(self, ufunc: np.ufunc, method: str, *inputs: Any, **kwargs: Any) -> Any:
        out = kwargs.get("out")
        if out is not None:
            kwargs["out"] = tuple(_plain(o) for o in out)
        result = getattr(ufunc, method)(*(_plain(x) for x in inputs), **kwargs)
        CALLS[f"{ufunc.__name__}.{method}" if method != "__call__" else ufunc.__name__] += 1
        moved = sum(_nbytes(x) for x in inputs)
        if out is None:
            TOTALS["new arrays"] += 1
            TOTALS["bytes allocated"] += _nbytes(result)
        moved += _nbytes(result) if out is None else sum(_nbytes(o) for o in out)
        TOTALS["bytes moved"] += moved
        if out is not None:  # hand back the caller's own arrays: ``a += b`` rebinds ``a``
            return out[0] if len(out) == 1 else out
        return result.view(Counted) if isinstance(result, np.ndarray) else result

    def __array_function__(self, func: Any, types: Any, args: Any, kwargs: Any) -> Any:
        if func is np.take:  # values, index, out=, mode=
            CALLS["gather (np.take)"] += 1
            values, index = args[0], args[1]
            out = kwargs.get("out")
            if out is None:
                TOTALS["new arrays"] += 1
                TOTALS["bytes allocated"] += len(index) * values.itemsize
            TOTALS["bytes moved"] += 2 * len(index) * values.itemsize + _nbytes(index)
        return super().__array_function__(func, types, args, kwargs)

    def fill(self, value: Any) -> None:
        CALLS["fill"] += 1
        TOTALS["bytes moved"] += self.nbytes
        super().fill(value)

    def __getitem__(self, index: Any) -> Any:
        result = super().__getitem__(index)
        if isinstance(index, np.ndarray) and isinstance(result, np.ndarray):
            CALLS["gather (fancy index)"] += 1
            TOTALS["new arrays"] += 1
            TOTALS["bytes allocated"] += result.nbytes
            TOTALS["bytes moved"] += 2 * result.nbytes + index.nbytes
        return result


def _count_scatter() -> None:
    """Count ``Incidence.sum`` by its sizes (it runs in SciPy's compiled kernel; the
    zeroing of its result counts as a fill, or a new array where it makes one)."""
    original = scatter.Incidence.sum

    def counted(self: scatter.Incidence, values: np.ndarray) -> np.ndarray:
        CALLS["scatter (csc matvec)"] += 1
        nnz = len(self.indices)
        TOTALS["bytes moved"] += nnz * (16 + 4 + 16) + 16 * self.shape[1] + 32 * self.shape[0]
        return original(self, _plain(values))

    scatter.Incidence.sum = counted  # type: ignore[method-assign]


class _CountingNumpy:
    """numpy, except that the array constructors return ``Counted`` arrays (and are
    counted): put in place of ``np`` in the engine's modules, so that accumulators, history
    columns and scatter results count too."""

    CONSTRUCTORS = ("zeros", "empty", "ones", "full", "zeros_like", "empty_like", "full_like")

    def __getattr__(self, name: str) -> Any:
        value = getattr(np, name)
        if name not in self.CONSTRUCTORS:
            return value

        def construct(*args: Any, **kwargs: Any) -> Any:
            result = value(*args, **kwargs)
            CALLS[name] += 1
            TOTALS["new arrays"] += 1
            TOTALS["bytes allocated"] += result.nbytes
            TOTALS["bytes moved"] += result.nbytes
            return result.view(Counted)

        return construct


def _counting(state: Any) -> None:
    """View every buffer of ``state`` as ``Counted`` (its views follow), and let the
    engine's modules build Counted arrays."""
    for name in ("_pos_all", "_vel_all", "_diam_all"):
        setattr(state, name, getattr(state, name).view(Counted))
    for name, buf in state._columns.items():
        state._columns[name] = buf.view(Counted)
    state._refresh_views()
    for module in (contacts, neighbours, scatter, simulation, state_module):
        module.np = _CountingNumpy()  # type: ignore[attr-defined]


def bandwidth(mib: int = 32, rounds: int = 7) -> dict[str, float]:
    """Copy and random-gather bandwidth (bytes/s, best of ``rounds``) on ``mib`` MiB."""
    n = mib * 2**20 // 16
    src = np.random.default_rng(0).standard_normal(n) + 0j
    dst = np.empty_like(src)
    index = np.random.default_rng(1).permutation(n)
    local = np.arange(n)
    best: dict[str, float] = {}
    for label, fn, moved in (
        ("copy", lambda: np.copyto(dst, src), 2 * src.nbytes),
        ("gather, random", lambda: np.take(src, index, out=dst), 2 * src.nbytes + index.nbytes),
        ("gather, in order", lambda: np.take(src, local, out=dst), 2 * src.nbytes + index.nbytes),
    ):
        times = []
        for _ in range(rounds):
            tick = time.perf_counter()
            fn()
            times.append(time.perf_counter() - tick)
        best[label] = moved / min(times)
    return best


WARMUP = {"fig1": 30_000, "fig1_10k": 30_000}  # until the poured particles have landed
DEFAULT_WARMUP = 200


def census(name: str, steps: int, warmup: int | None = None) -> dict[str, Any]:
    """Timed throughput of ``steps`` steps of the built-in ``name`` after ``warmup`` steps,
    then the counts per step of the ``steps`` steps that follow."""
    scene = granflow.load_scene(name)
    scene.data["observers"] = {}
    sim = granflow.Simulation(scene)
    sim.run(WARMUP.get(name, DEFAULT_WARMUP) if warmup is None else warmup)
    tick = time.perf_counter()
    sim.run(steps)
    seconds = time.perf_counter() - tick
    n = sim.state.n_alive
    _counting(sim.state)
    sim.neighbours.invalidate()  # a rebuild now builds the lists from Counted arrays
    sim.run(1)
    CALLS.clear()
    TOTALS.clear()
    sim.run(steps)
    return {
        "scene": name,
        "particles": n,
        "contacts": int(sim.pairs.size),
        "touching": int(np.count_nonzero(sim.pairs.touch)),
        "steps": steps,
        "calls": {k: v / steps for k, v in CALLS.most_common()},
        "calls per step": sum(CALLS.values()) / steps,
        "new arrays per step": TOTALS["new arrays"] / steps,
        "bytes allocated per particle-step": TOTALS["bytes allocated"] / steps / n,
        "bytes moved per particle-step": TOTALS["bytes moved"] / steps / n,
        "particle-steps/s": n * steps / seconds,
        "us per step": 1e6 * seconds / steps,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", action="append", help="built-in scene (repeatable)")
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--warmup", type=int, help="steps first (default: per scene)")
    parser.add_argument("--markdown", action="store_true", help="print tables for the docs")
    args = parser.parse_args(argv)
    _count_scatter()
    bw = bandwidth()
    print(", ".join(f"{k}: {v / 1e9:.2f} GB/s" for k, v in bw.items()))
    rows = [
        census(s, args.steps, args.warmup) for s in args.scene or ["fig1", "fig1_10k", "pile_100k"]
    ]
    for row in rows:
        limit = bw["copy"] / row["bytes moved per particle-step"]
        row["limit, copy bandwidth"] = limit
        row["fraction of the limit"] = row["particle-steps/s"] / limit
        if not args.markdown:
            print(row)
    if args.markdown:
        print(
            "| scene | N | contacts | numpy calls / step | new arrays / step | bytes moved / "
            "particle-step | M particle-steps/s | bound at copy bandwidth (M/s) | fraction |"
        )
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in rows:
            print(
                f"| {r['scene']} | {r['particles']:,} | {r['contacts']:,} | "
                f"{r['calls per step']:.1f} | {r['new arrays per step']:.1f} | "
                f"{r['bytes moved per particle-step']:.0f} | {r['particle-steps/s'] / 1e6:.2f} | "
                f"{r['limit, copy bandwidth'] / 1e6:.1f} | {r['fraction of the limit']:.2f} |"
            )


if __name__ == "__main__":
    main()
