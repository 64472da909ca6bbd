"""What one step asks of numpy: calls, new arrays, bytes moved, and the machine's limit.

    python benchmarks/step_census.py                       # fig1, fig1_10k, pile_100k
    python benchmarks/step_census.py --scene fig1 --steps 200 --markdown
    python benchmarks/step_census.py --scene pile_100k --set numerics.dtype=float32

For each scene (observers left out) it runs ``--warmup`` steps (by default 30,000 for fig1
and fig1_10k, whose particles placed at random have landed by then, 200 for pile_100k),
times ``--steps`` steps, then counts ``--steps`` more with the state's arrays viewed as
``Counted``, an ndarray subclass that counts every ufunc call (operators included), gather
(``take`` or a fancy index), ``fill`` and new array, with the bytes each reads and
writes; the engine's array constructors make Counted arrays while it counts, and the sparse
scatter is counted by its own sizes (values, indices, pointers, result). Bytes moved are a streaming
count: what a step would move between memory and the core if nothing stayed in a cache.

The machine's limit: the copy bandwidth (``np.copyto``, read + write) and a random gather
(``np.take`` with shuffled indices: values and indices read, values written) on 32 MiB, the
copy bandwidth again on arrays the size of one of the scene's contact arrays (where its
work arrays live in the caches), and the time of one numpy call on a tiny array. A step
that makes C calls and moves B bytes cannot take less than C t_call + B / bandwidth; the
timed throughput (plain arrays, no counting) is given as a fraction of that bound.
"""

from __future__ import annotations

import argparse
import contextlib
import time
from collections import Counter
from collections.abc import Iterator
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

    def take(self, index: Any, axis: Any = None, out: Any = None, mode: str = "raise") -> Any:
        """A gather (``np.take`` on a Counted array ends here too)."""
        CALLS["gather (take)"] += 1
        if out is None:
            TOTALS["new arrays"] += 1
            TOTALS["bytes allocated"] += len(index) * self.itemsize
        TOTALS["bytes moved"] += 2 * len(index) * self.itemsize + _nbytes(index)
        return super().take(index, axis=axis, out=out, mode=mode)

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


@contextlib.contextmanager
def counting(state: Any) -> Iterator[None]:
    """View every buffer of ``state`` as ``Counted`` (its views follow), let the engine's
    modules build Counted arrays, and count ``Incidence.sum`` by its sizes (it runs in
    SciPy's compiled kernel; the zeroing of its result counts as a fill); undone on exit."""
    for name in ("_pos_all", "_vel_all", "_diam_all"):
        setattr(state, name, getattr(state, name).view(Counted))
    for name, buf in state._columns.items():
        state._columns[name] = buf.view(Counted)
    state._refresh_views()
    modules = (contacts, neighbours, scatter, simulation, state_module)
    original = scatter.Incidence.sum

    def counted_sum(self: scatter.Incidence, values: np.ndarray) -> np.ndarray:
        CALLS["scatter (csc matvec)"] += 1
        nnz = len(self.indices)
        TOTALS["bytes moved"] += nnz * (16 + 4 + 16) + 16 * self.shape[1] + 32 * self.shape[0]
        return original(self, _plain(values))

    try:
        for module in modules:
            module.np = _CountingNumpy()  # type: ignore[attr-defined]
        scatter.Incidence.sum = counted_sum  # type: ignore[method-assign]
        yield
    finally:
        for module in modules:
            module.np = np  # type: ignore[attr-defined]
        scatter.Incidence.sum = original  # type: ignore[method-assign]


def bandwidth(mib: float = 32, rounds: int = 7) -> dict[str, float]:
    """Copy and random-gather bandwidth (bytes/s, best of ``rounds``) on ``mib`` MiB."""
    n = int(mib * 2**20) // 16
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


def census(
    name: str, steps: int, warmup: int | None = None, overrides: tuple[str, ...] = ()
) -> dict[str, Any]:
    """Timed throughput of ``steps`` steps of the built-in ``name`` (with ``overrides``,
    ``key=value``) after ``warmup`` steps, then the counts per step of the ``steps`` steps
    that follow."""
    scene = granflow.load_scene(name, list(overrides))
    scene = scene.with_overrides(observers={})
    sim = granflow.Simulation(scene)
    sim.run(WARMUP.get(name, DEFAULT_WARMUP) if warmup is None else warmup)
    tick = time.perf_counter()
    sim.run(steps)
    seconds = time.perf_counter() - tick
    n = sim.state.n_alive
    with counting(sim.state):
        sim.engine.neighbours.invalidate()  # a rebuild now builds the lists from Counted arrays
        sim.run(1)
        CALLS.clear()
        TOTALS.clear()
        sim.run(steps)
    return {
        "scene": name,
        "particles": n,
        "contacts": int(sim.engine.pairs.size),
        "touching": int(np.count_nonzero(sim.engine.pairs.touch)),
        "steps": steps,
        "calls": {k: v / steps for k, v in CALLS.most_common()},
        "calls per step": sum(CALLS.values()) / steps,
        "new arrays per step": TOTALS["new arrays"] / steps,
        "bytes allocated per particle-step": TOTALS["bytes allocated"] / steps / n,
        "bytes moved per particle-step": TOTALS["bytes moved"] / steps / n,
        "particle-steps/s": n * steps / seconds,
        "us per step": 1e6 * seconds / steps,
    }


def call_time(rounds: int = 20_000) -> float:
    """Seconds of one numpy call on a tiny array (``np.add`` into ``out=``, best of 5)."""
    a, out = np.ones(16), np.empty(16)
    best = []
    for _ in range(5):
        tick = time.perf_counter()
        for _ in range(rounds):
            np.add(a, a, out=out)
        best.append((time.perf_counter() - tick) / rounds)
    return min(best)


def bound(row: dict[str, Any], t_call: float, copy: float) -> float:
    """The fastest the step could run (particle-steps/s): its numpy calls at ``t_call``
    each plus its bytes moved at the ``copy`` bandwidth."""
    n = row["particles"]
    seconds = row["calls per step"] * t_call + row["bytes moved per particle-step"] * n / copy
    return n / seconds


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", action="append", help="built-in scene (repeatable)")
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--warmup", type=int, help="steps first (default: per scene)")
    parser.add_argument("--markdown", action="store_true", help="print tables for the docs")
    parser.add_argument(
        "--set", action="append", default=[], help="scene override key=value (repeatable)"
    )
    args = parser.parse_args(argv)
    big = bandwidth()
    t_call = call_time()
    print(", ".join(f"{k} (32 MiB): {v / 1e9:.2f} GB/s" for k, v in big.items()))
    print(f"one numpy call on 16 elements: {t_call * 1e6:.2f} us")
    rows = [
        census(s, args.steps, args.warmup, tuple(args.set))
        for s in args.scene or ["fig1", "fig1_10k", "pile_100k"]
    ]
    for row in rows:  # copy bandwidth on arrays the size of one contact array of the scene
        row["copy bandwidth at its size"] = bandwidth(max(row["contacts"] * 16 / 2**20, 0.0625))[
            "copy"
        ]
        row["bound"] = bound(row, t_call, row["copy bandwidth at its size"])
        row["fraction of the bound"] = row["particle-steps/s"] / row["bound"]
        if not args.markdown:
            print(row)
    if args.markdown:
        print(
            "| scene | N | contacts | numpy calls / step | new arrays / step | bytes moved / "
            "particle-step | copy GB/s at its size | M particle-steps/s | bound (M/s) | "
            "fraction |"
        )
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in rows:
            print(
                f"| {r['scene']} | {r['particles']:,} | {r['contacts']:,} | "
                f"{r['calls per step']:.1f} | {r['new arrays per step']:.1f} | "
                f"{r['bytes moved per particle-step']:.0f} | "
                f"{r['copy bandwidth at its size'] / 1e9:.1f} | "
                f"{r['particle-steps/s'] / 1e6:.2f} | {r['bound'] / 1e6:.1f} | "
                f"{r['fraction of the bound']:.2f} |"
            )


if __name__ == "__main__":
    main()
