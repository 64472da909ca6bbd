"""The cases ``granflow compare`` measures, each one timed run of plain data to plain
numbers: a two-disc collision (restitution, contact time), an elastic gas (its energy at the
end) and a short hopper (discharge rate, probe variance).

A case is a function of ``(tables, dt, size)``: the model's ``forces``, ``integrator`` and
``numerics`` tables, the time step and the sizes (``plan.SIZES``); it returns
``{"values": {quantity: value}, "noise": {quantity: standard error}, "cost": seconds per
particle-step, "status": "ok" or why not}``. Timings are one core's wall clock.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import GranflowError, InstabilityError
from ..scene import Scene
from ..simulation import Simulation

SPEED = 20.0  # head-on impact speed, d0 / s: a fall of 20 d0 under g = 10, as in the hopper
COLLISION_CAP = 0.2  # simulated seconds a collision may last before it counts as stuck
GAS_SEED = 7  # the gas's random start
HOPPER = "small_hopper"  # the hopper case's scene (200 particles, seed 7)
GAS_DISCS = 80
PROBE_BOX, PROBE_HEIGHT = 1.56, 6.0  # the paper's density box, centred on the axis, d0
SAMPLE_S = 0.02  # simulated seconds between two samples of the hopper

Result = dict[str, Any]


def _scene(data: dict[str, Any], tables: dict[str, Any], dt: float, steps: int) -> Scene:
    """``data`` with the model's tables, ``dt`` and ``steps``."""
    data = {**data, **tables}
    data["scene"] = {**data.get("scene", {}), "dt": dt, "steps": steps}
    return Scene(data)


def _outcome(measure: Callable[[], Result]) -> Result:
    """``measure()``, with the warnings it gave (each once) and an instability or a refusal
    as its status rather than an exception."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = measure()
        except InstabilityError as exc:
            refused = exc.step == 0
            status = f"{'refused by the pre-flight' if refused else 'unstable'}: {exc.reason}"
            result = {"values": {}, "noise": {}, "cost": math.nan, "status": status}
        except GranflowError as exc:
            result = {"values": {}, "noise": {}, "cost": math.nan, "status": f"failed: {exc}"}
    said = list(dict.fromkeys(str(w.message) for w in caught))
    return {**result, "warnings": "; ".join(said)}


# -- two discs ------------------------------------------------------------------------------
def _two_discs(tables: dict[str, Any], dt: float, steps: int) -> Simulation:
    """Two d0 discs (mass 1) 5.5 steps apart, meeting head-on at SPEED."""
    gap = 5.5 * SPEED * dt
    data = {
        "scene": {"gravity": 0.0},
        "particles": {
            "positions": [[-0.5 - 0.5 * gap, 0.0], [0.5 + 0.5 * gap, 0.0]],
            "velocities": [[0.5 * SPEED, 0.0], [-0.5 * SPEED, 0.0]],
        },
        "stability": {"preflight": "off"},
    }
    sim = Simulation(_scene(data, tables, dt, steps))
    sim.start()
    return sim


def collision(tables: dict[str, Any], dt: float, size: dict[str, Any]) -> Result:
    """Contact time (between the steps where the overlap changes sign, interpolated) and
    restitution of the head-on collision; its cost is that of the same steps run at once."""

    def measure() -> Result:
        cap = math.ceil(COLLISION_CAP / dt)
        sim = _two_discs(tables, dt, cap)
        s = sim.state

        def overlap() -> float:
            return 1.0 - abs(complex(s.pos[1] - s.pos[0]))

        previous, t_in, steps = overlap(), math.nan, 0
        while steps < cap:
            sim.run(1)
            steps += 1
            now = overlap()
            if math.isnan(t_in) and now > 0:
                t_in = sim.time - dt * now / (now - previous)
            elif not math.isnan(t_in) and now <= 0:
                t_out = sim.time - dt * now / (now - previous)
                values = {
                    "contact_time": t_out - t_in,
                    "restitution": float((s.vel[1] - s.vel[0]).real) / SPEED,
                }
                return {"values": values, "noise": {}, "cost": _timed(tables, dt, steps)}
            previous = now
        return {"values": {}, "noise": {}, "cost": math.nan, "status": "the discs never parted"}

    return {"status": "ok", **_outcome(measure)}


def _timed(tables: dict[str, Any], dt: float, steps: int) -> float:
    """Seconds per particle-step of ``steps`` steps of the collision run in one call."""
    sim = _two_discs(tables, dt, steps)
    tick = time.perf_counter()
    sim.run(steps)
    return (time.perf_counter() - tick) / (2 * steps)


# -- the elastic gas ------------------------------------------------------------------------
def gas_scene_data(n: int = GAS_DISCS, side: float = 12.0) -> dict[str, Any]:
    """n d0 discs at v_rms = 2 d0/s on a jittered grid in a closed box of line walls, no
    gravity (the gas of tests/test_physics.py)."""
    rng = np.random.default_rng(GAS_SEED)
    per_row = math.ceil(math.sqrt(n))
    pitch = side / per_row
    centres = (np.arange(per_row) + 0.5) * pitch - 0.5 * side
    grid = np.array([(x, y) for x in centres for y in centres][:n])
    grid += rng.uniform(-0.1, 0.1, grid.shape) * (pitch - 1.0)
    vel = rng.normal(0.0, 2.0 / math.sqrt(2.0), (n, 2))
    vel -= vel.mean(axis=0)
    h = 0.5 * side
    corners = [[-h, -h], [h, -h], [h, h], [-h, h]]
    return {
        "scene": {"gravity": 0.0},
        "particles": {"positions": grid.tolist(), "velocities": vel.tolist()},
        "walls": {
            "model": "line_wall",
            "segments": [{"a": corners[k], "b": corners[(k + 1) % 4]} for k in range(4)],
        },
        "stability": {"preflight": "off"},
    }


def _touching(sim: Simulation) -> bool:
    return any(group.size and bool(np.any(group.xi > 0)) for group in sim.engine.contact_groups)


def _kinetic(sim: Simulation) -> float:
    s = sim.state
    return 0.5 * float(np.sum(s.mass * np.abs(s.vel) ** 2))


def gas(tables: dict[str, Any], dt: float, size: dict[str, Any]) -> Result:
    """The gas's kinetic energy over its start's, at the first step after ``gas_seconds``
    with no contact (where it is all the energy there is); cost from the run up to then."""

    def measure() -> Result:
        steps = max(1, round(size["gas_seconds"] / dt))
        sim = Simulation(_scene(gas_scene_data(), tables, dt, steps))
        sim.start()
        k0 = _kinetic(sim)
        tick = time.perf_counter()
        sim.run(steps)
        cost = (time.perf_counter() - tick) / (steps * sim.state.n_alive)
        for _ in range(steps):  # contacts last a few ms: a free moment comes soon
            if not _touching(sim):
                break
            sim.run(1)
        return {"values": {"energy": _kinetic(sim) / k0}, "noise": {}, "cost": cost}

    return {"status": "ok", **_outcome(measure)}


# -- the hopper -----------------------------------------------------------------------------
def hopper(tables: dict[str, Any], dt: float, size: dict[str, Any]) -> Result:
    """The small hopper from its random start for ``hopper_seconds``: the discharge rate
    (least squares on the count discharged after ``hopper_from``, its standard error
    inflated for the residuals' correlation) and the variance of the particles counted in
    the probe box over the same samples (standard error from four blocks)."""

    def measure() -> Result:
        steps = round(size["hopper_seconds"] / dt)
        data = Scene.load(HOPPER).to_dict()
        sim = Simulation(_scene(data, tables, dt, steps))
        sim.start()
        sample = max(1, round(SAMPLE_S / dt))
        alive0, work = sim.state.n_alive, 0
        times, counts, probe = [], [], []
        tick = time.perf_counter()
        while sim.step < steps:
            alive, step = sim.state.n_alive, sim.step
            sim.run(min(sample, steps - sim.step))
            work += (sim.step - step) * alive
            pos = sim.state.pos[sim.state.alive]
            inside = (np.abs(pos.real) < 0.5 * PROBE_BOX) & (
                np.abs(pos.imag - PROBE_HEIGHT) < 0.5 * PROBE_BOX
            )
            times.append(sim.time)
            counts.append(alive0 - sim.state.n_alive)
            probe.append(int(np.count_nonzero(inside)))
        cost = (time.perf_counter() - tick) / max(work, 1)
        keep = np.asarray(times) >= size["hopper_from"]
        rate, rate_err = _rate(np.asarray(times)[keep], np.asarray(counts, float)[keep])
        variance, variance_err = _variance(np.asarray(probe, float)[keep])
        return {
            "values": {"discharge_rate": rate, "probe_variance": variance},
            "noise": {"discharge_rate": rate_err, "probe_variance": variance_err},
            "cost": cost,
        }

    return {"status": "ok", **_outcome(measure)}


def _rate(t: np.ndarray, count: np.ndarray) -> tuple[float, float]:
    """Slope of ``count`` against ``t`` and its standard error, inflated by the residuals'
    lag-1 correlation (a counting process's residuals are correlated)."""
    if len(t) < 4:
        return math.nan, math.nan
    (slope, icept), cov = np.polyfit(t, count, 1, cov=True)
    resid = count - (slope * t + icept)
    r1 = float(np.corrcoef(resid[:-1], resid[1:])[0, 1]) if np.std(resid) > 0 else 0.0
    r1 = min(max(r1, 0.0), 0.95)
    return float(slope), float(math.sqrt(cov[0, 0]) * math.sqrt((1 + r1) / (1 - r1)))


def _variance(samples: np.ndarray) -> tuple[float, float]:
    """The variance of ``samples`` and its standard error over four consecutive blocks."""
    if len(samples) < 8:
        return math.nan, math.nan
    blocks = [float(np.var(b, ddof=1)) for b in np.array_split(samples, 4)]
    return float(np.var(samples, ddof=1)), float(np.std(blocks, ddof=1) / 2.0)


def seeds() -> dict[str, int]:
    """The seed each random case starts from: the gas's, the hopper scene's own."""
    return {"gas": GAS_SEED, "hopper": Scene.load(HOPPER).seed}


CASES: dict[str, Callable[[dict[str, Any], float, dict[str, Any]], Result]] = {
    "collision": collision,
    "gas": gas,
    "hopper": hopper,
}
# what each case measures, in the table's order
QUANTITIES = {
    "collision": ("restitution", "contact_time"),
    "gas": ("energy",),
    "hopper": ("discharge_rate", "probe_variance"),
}
