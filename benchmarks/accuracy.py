"""Speed against accuracy: how each integrator, time step and force model trades cost for
error, with the numbers written as a markdown table and a plot.

    python benchmarks/accuracy.py --out docs/          # full run (a few minutes)
    python benchmarks/accuracy.py --out /tmp/x --quick  # smoke run (well under a minute)

Measured:
(a) two bodies, head-on at 1 d0/s: contact-time and restitution error against steps per
    collision, per integrator; elastic Hertz against the closed form t_c = 3.2181
    (m_eff/Y)^(2/5) v^(-1/5), e = 1 (the constant taken from a fine ODE solution, 3.21807,
    since the 4-digit one is 1e-5 off), and Hertz with the dashpot at G = 0.1 against the
    ODE solution (scipy, rtol 1e-12; DESIGN.md's table gives e = 0.833);
(b) an elastic gas (80 discs, Hertz, line-wall box): energy drift per unit time against dt;
(c) the fig1-sized hopper (1,500 particles, benchmarks/hoppers.py; 200 with --quick), from
    its settled pile with the gate opened: discharge rate and packing fraction against dt
    (per integrator) and against the force model;
(d) a Pareto table (cost per simulated second against error) in pareto.md and pareto.png,
    and every number in accuracy.json;
(e) single precision (``[numerics] dtype = "float32"``) beside double: velocity Verlet at
    the dts of ``FLOAT32_DTS`` through (a) to (d), on the same front.

Timings are wall-clock on whatever machine runs this; compare them only within one run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))

import hoppers  # noqa: E402

import granflow  # noqa: E402

Y = 1e6
HERTZ_TIME = 3.2181
G_DAMPED = 0.1  # the dashpot's G = gamma (m_eff / Y)^(2/5) v^(-1/5) of case (a)
INTEGRATORS = ("velocity_verlet", "semi_implicit_euler", "gear5")
FLOAT32_DTS = [1e-4, 2e-4, 4e-4]  # velocity Verlet in single precision, case (e)


def method(integrator: str, dtype: str) -> str:
    """An integrator's name with its precision where that is not the default."""
    return integrator if dtype == "float64" else f"{integrator} ({dtype})"


# -- (a) two bodies ---------------------------------------------------------------------------
def reference_collision(gamma: float, m_eff: float, v: float) -> tuple[float, float]:
    """(contact time, restitution) of m_eff xi'' = -Y xi^1.5 - gamma m_eff xi' from xi = 0,
    xi' = v, solved with rtol 1e-12; the normal force may turn attractive (granflow's
    default, ``clip = false``)."""

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        xi, rate = y
        return [rate, -Y / m_eff * max(xi, 0.0) ** 1.5 - gamma * rate]

    def leaves(_t: float, y: np.ndarray) -> float:
        return y[0]

    leaves.terminal, leaves.direction = True, -1  # type: ignore[attr-defined]
    scale = HERTZ_TIME * (m_eff / Y) ** 0.4 * v**-0.2
    sol = solve_ivp(
        rhs,
        (0.0, 10 * scale),
        [0.0, v],
        events=leaves,
        rtol=1e-12,
        atol=1e-15,
        max_step=scale / 200,
    )
    t_end = float(sol.t_events[0][0])
    return t_end, -float(sol.y_events[0][0][1]) / v


def simulated_collision(
    integrator: str,
    steps_per_collision: float,
    gamma: float,
    v: float = 1.0,
    dtype: str = "float64",
) -> tuple[float, float, float]:
    """Two d0 discs (mass 1) meeting head-on at ``v`` in contact precision ``dtype``;
    returns (contact time, restitution, dt). dt = elastic contact time /
    ``steps_per_collision``; the run starts 5.5 steps from contact; contact begins and ends
    where the overlap changes sign, interpolated."""
    m_eff = 0.5
    dt = HERTZ_TIME * (m_eff / Y) ** 0.4 * v**-0.2 / steps_per_collision
    gap = 5.5 * v * dt
    forces: dict[str, Any] = {"hertz": {"Y": Y}}
    if gamma > 0:
        forces["normal_dashpot"] = {"gamma": gamma}
    sc = granflow.Scene(
        {
            "scene": {"dt": dt, "steps": 1, "gravity": 0.0},
            "particles": {
                "positions": [[-0.5 - 0.5 * gap, 0.0], [0.5 + 0.5 * gap, 0.0]],
                "velocities": [[0.5 * v, 0.0], [-0.5 * v, 0.0]],
            },
            "forces": forces,
            "integrator": {"name": integrator},
            "numerics": {"dtype": dtype},
            "stability": {"preflight": "off"},
        }
    )
    sim = granflow.Simulation(sc)
    sim.start()
    s = sim.state

    def overlap() -> float:
        return 1.0 - abs(complex(s.pos[1] - s.pos[0]))

    previous, t_in = overlap(), None
    for _ in range(round(20 * steps_per_collision) + 50):
        sim.run(1)
        now = overlap()
        if t_in is None and now > 0:
            t_in = sim.time - dt * now / (now - previous)
        elif t_in is not None and now <= 0:
            t_out = sim.time - dt * now / (now - previous)
            return t_out - t_in, float((s.vel[1] - s.vel[0]).real) / v, dt
        previous = now
    return math.nan, math.nan, dt


def two_bodies(spcs: list[float]) -> list[dict[str, Any]]:
    """Case (a): errors against steps per (elastic) collision, per integrator, and for
    velocity Verlet in single precision too."""
    m_eff, v = 0.5, 1.0
    scale = (m_eff / Y) ** 0.4 * v**-0.2
    gamma = G_DAMPED / scale
    t_el = reference_collision(0.0, m_eff, v)[0]  # 3.21807 scale: the 4-digit 3.2181 is 1e-5 off
    t_damped, e_damped = reference_collision(gamma, m_eff, v)
    rows = []
    methods = [(i, "float64") for i in INTEGRATORS] + [("velocity_verlet", "float32")]
    for integrator, dtype in methods:
        for spc in spcs:
            t_c, e, dt = simulated_collision(integrator, spc, 0.0, v, dtype)
            t_d, e_d, _ = simulated_collision(integrator, spc, gamma, v, dtype)
            rows.append(
                {
                    "integrator": integrator,
                    "dtype": dtype,
                    "steps_per_collision": spc,
                    "dt": dt,
                    "contact_time_error": t_c / t_el - 1.0,
                    "elastic_restitution_error": e - 1.0,
                    "damped_contact_time_error": t_d / t_damped - 1.0,
                    "damped_restitution_error": e_d - e_damped,
                    "reference_damped_restitution": e_damped,
                }
            )
    return rows


# -- (b) elastic gas --------------------------------------------------------------------------
def gas_scene(
    dt: float, integrator: str, n: int = 80, side: float = 12.0, dtype: str = "float64"
) -> granflow.Scene:
    """The elastic gas of tests/test_physics.py: n d0 discs, Hertz only, v_rms = 2, in
    contact precision ``dtype``."""
    rng = np.random.default_rng(7)
    per_row = math.ceil(math.sqrt(n))
    pitch = side / per_row
    centres = (np.arange(per_row) + 0.5) * pitch - 0.5 * side
    grid = np.array([(x, y) for x in centres for y in centres][:n])
    grid += rng.uniform(-0.1, 0.1, grid.shape) * (pitch - 1.0)
    vel = rng.normal(0.0, 2.0 / math.sqrt(2.0), (n, 2))
    vel -= vel.mean(axis=0)
    h = 0.5 * side
    corners = [[-h, -h], [h, -h], [h, h], [-h, h]]
    return granflow.Scene(
        {
            "scene": {"dt": dt, "steps": 1, "gravity": 0.0},
            "particles": {"positions": grid.tolist(), "velocities": vel.tolist()},
            "forces": {"hertz": {"Y": Y}},
            "walls": {
                "model": "line_wall",
                "segments": [{"a": corners[k], "b": corners[(k + 1) % 4]} for k in range(4)],
            },
            "integrator": {"name": integrator},
            "numerics": {"dtype": dtype},
            "stability": {"preflight": "off"},
        }
    )


def total_energy(sim: granflow.Simulation) -> float:
    """Kinetic energy plus the Hertz energy 2/5 Y xi^(5/2) of every contact."""
    s = sim.state
    energy = 0.5 * float(np.sum(s.mass * np.abs(s.vel) ** 2))
    for group in sim.engine.contact_groups:
        if group.size:
            energy += 0.4 * Y * float(np.sum(group.xi.astype(float) ** 2.5))
    return energy


def elastic_gas(dts: list[float], seconds: float, float32_dts: list[float]) -> list[dict[str, Any]]:
    """Case (b): energy drift per unit time (and the largest excursion) against dt; velocity
    Verlet in single precision at ``float32_dts``."""
    rows = []
    runs = [(i, "float64", dt) for i in INTEGRATORS for dt in dts]
    runs += [("velocity_verlet", "float32", dt) for dt in float32_dts]
    for integrator, dtype, dt in runs:
        sim = granflow.Simulation(gas_scene(dt, integrator, dtype=dtype))
        sim.start()
        e0 = total_energy(sim)
        chunk = max(1, round(0.01 / dt))
        worst, status = 0.0, "ok"
        tick = time.perf_counter()
        try:
            while sim.time < seconds - 0.5 * dt:
                sim.run(min(chunk, round((seconds - sim.time) / dt)))
                worst = max(worst, abs(total_energy(sim) - e0) / e0)
        except granflow.InstabilityError as exc:
            status = f"unstable at step {exc.step}"
        wall = time.perf_counter() - tick
        drift = (total_energy(sim) - e0) / e0 / sim.time if status == "ok" else math.nan
        rows.append(
            {
                "integrator": integrator,
                "dtype": dtype,
                "dt": dt,
                "steps_per_collision": sim.preflight.steps_per_collision,
                "status": status,
                "energy_drift_per_s": drift,
                "max_energy_error": worst if status == "ok" else math.nan,
                "wall_s_per_simulated_s": wall / max(sim.time, dt),
            }
        )
    return rows


# -- (c) the hopper ---------------------------------------------------------------------------
@dataclass
class HopperRun:
    """One flowing-hopper run from the settled pile."""

    label: str
    study: str  # "dt": the paper's model at one dt; "model": one force model at 2e-4
    integrator: str
    model: str
    dt: float
    dtype: str = "float64"  # contact precision
    status: str = "ok"
    discharge_rate: float = math.nan  # particles / s
    discharge_rate_err: float = math.nan
    packing_fraction: float = math.nan
    packing_fraction_err: float = math.nan
    discharged: int = 0
    wall_s_per_simulated_s: float = math.nan
    us_per_particle_step: float = math.nan
    extra: dict[str, Any] = field(default_factory=dict)


def window_area_fraction(
    pos: np.ndarray, diam: np.ndarray, geometry: hoppers.Geometry, y0: float, y1: float
) -> float:
    """Area of the discs whose centres lie in the wedge between heights y0 and y1, over the
    area of that part of the wedge (a centre-count estimate)."""
    tan_h = math.tan(math.radians(geometry.theta) / 2.0)
    inside = (pos.imag >= y0) & (pos.imag < y1)
    inside &= np.abs(pos.real) <= 0.5 * geometry.outlet + pos.imag * tan_h
    area = geometry.outlet * (y1 - y0) + tan_h * (y1 * y1 - y0 * y0)
    return float(np.sum(0.25 * math.pi * diam[inside] ** 2)) / area


def hopper_run(
    pile: hoppers.Pile,
    label: str,
    study: str,
    integrator: str,
    model: str,
    dt: float,
    seconds: float,
    dtype: str = "float64",
) -> HopperRun:
    """Open the settled pile's gate and run ``seconds``: discharge rate (least squares on the
    count after the first 40 %, which covers the start-up: the first particles need ~0.7 s
    to fall from the outlet to the sink 2 d0 below; its standard error from the residuals,
    inflated for their correlation) and packing fraction
    of the window 0.15 H to 0.45 H (H the pile's height; mean and standard error over
    samples every 0.05 s), with the wall time per simulated second."""
    run = HopperRun(label, study, integrator, model, dt, dtype)
    sim = hoppers.from_pile(
        pile, forces=hoppers.FORCE_MODELS[model], integrator=integrator, dt=dt, dtype=dtype
    )
    hoppers.open_gate(sim)
    geometry = hoppers.Geometry.for_count(pile.n)
    height = float(sim.state.pos.imag.max())
    y0, y1 = 0.15 * height, 0.45 * height
    sample = max(1, round(0.05 / dt))
    times, counts, packing = [], [], []
    alive0 = sim.state.n_alive
    tick, particle_steps = time.perf_counter(), 0
    try:
        while sim.time < seconds - 0.5 * dt:
            alive, step = sim.state.n_alive, sim.step
            try:
                sim.run(sample)
            finally:
                particle_steps += (sim.step - step) * alive
            times.append(sim.time)
            counts.append(alive0 - sim.state.n_alive)
            s = sim.state
            live = s.alive
            packing.append(window_area_fraction(s.pos[live], s.diam[live], geometry, y0, y1))
    except granflow.InstabilityError as exc:
        refused = exc.step == sim.step == 0  # the pre-flight said no: nothing was run
        run.status = "refused by the pre-flight" if refused else f"unstable at step {exc.step}"
        run.status += f": {exc.reason}"
    wall = time.perf_counter() - tick
    run.wall_s_per_simulated_s = wall / max(sim.time, dt)
    run.us_per_particle_step = 1e6 * wall / max(particle_steps, 1)
    run.discharged = counts[-1] if counts else 0
    if run.status == "ok" and len(times) >= 5:
        t, c = np.asarray(times), np.asarray(counts, float)
        keep = t >= 0.4 * seconds
        (slope, icept), cov = np.polyfit(t[keep], c[keep], 1, cov=True)
        run.discharge_rate = float(slope)
        # residuals of a counting process are correlated: inflate by the lag-1 correlation
        resid = c[keep] - (slope * t[keep] + icept)
        r1 = float(np.corrcoef(resid[:-1], resid[1:])[0, 1]) if keep.sum() > 3 else 0.0
        inflate = math.sqrt((1 + max(r1, 0.0)) / (1 - min(max(r1, 0.0), 0.95)))
        run.discharge_rate_err = float(math.sqrt(cov[0, 0])) * inflate
        pf = np.asarray(packing)[keep]
        run.packing_fraction = float(pf.mean())
        run.packing_fraction_err = float(pf.std(ddof=1) / math.sqrt(max(len(pf) / 4.0, 1.0)))
    return run


def hopper_study(
    n: int,
    seconds: float,
    dts: dict[str, list[float]],
    models: list[str],
    float32_dts: list[float],
) -> list[HopperRun]:
    """Case (c): every integrator at its dts (paper's model), velocity Verlet in single
    precision at ``float32_dts``, every model with velocity Verlet at 2e-4."""
    pile = hoppers.settled_pile(n)
    runs = []
    plan = [(i, "float64", dt) for i, values in dts.items() for dt in values]
    plan += [("velocity_verlet", "float32", dt) for dt in float32_dts]
    for integrator, dtype, dt in plan:
        label = f"{method(integrator, dtype)} dt={dt:g}"
        runs.append(hopper_run(pile, label, "dt", integrator, "paper", dt, seconds, dtype))
        print(f"  hopper {label}: {runs[-1].status}", flush=True)
    for model in models:
        label = f"{model} (velocity_verlet, dt=2e-4)"
        runs.append(hopper_run(pile, label, "model", "velocity_verlet", model, 2e-4, seconds))
        print(f"  hopper {label}: {runs[-1].status}", flush=True)
    return runs


# -- (d) Pareto ---------------------------------------------------------------------------------
def pareto_front(points: list[tuple[float, float]]) -> list[bool]:
    """For (cost, error) points, True where no other point is at least as good in both and
    better in one."""
    flags = []
    for k, (c, e) in enumerate(points):
        dominated = any(
            (c2 <= c and e2 <= e and (c2 < c or e2 < e))
            for j, (c2, e2) in enumerate(points)
            if j != k
        )
        flags.append(not dominated and math.isfinite(c) and math.isfinite(e))
    return flags


def pareto_rows(
    runs: list[HopperRun], gas: list[dict[str, Any]], v: float = 1.0
) -> list[dict[str, Any]]:
    """One row per (integrator, dt) hopper run: its cost; the two-body error at that dt
    (head-on at 1 d0/s, dashpot G = 0.1: the larger of the contact-time and restitution
    errors); the elastic gas's largest |E - E0| / E0 over its run and energy drift per s at
    that dt (if measured); the error, the larger of the collision and gas errors, on which
    the Pareto front is taken; and the hopper's discharge rate and packing fraction against
    the finest stable run."""
    m_eff = 0.5
    scale = (m_eff / Y) ** 0.4 * v**-0.2
    t_el = HERTZ_TIME * scale
    gamma = G_DAMPED / scale
    t_ref, e_ref = reference_collision(gamma, m_eff, v)
    per_dt = [r for r in runs if r.study == "dt"]
    stable = [r for r in per_dt if r.status == "ok"]

    def rank(r: HopperRun) -> tuple[float, bool, bool]:
        return r.dt, r.dtype != "float64", r.integrator != "velocity_verlet"

    ref = min(stable, key=rank) if stable else None
    rows = []
    for r in per_dt:
        spc = t_el / r.dt
        t_d, e_d, _ = simulated_collision(r.integrator, spc, gamma, v, r.dtype)
        match = [
            g
            for g in gas
            if (g["integrator"], g["dtype"]) == (r.integrator, r.dtype)
            and math.isclose(g["dt"], r.dt)
        ]
        drift = match[0]["energy_drift_per_s"] if match else math.nan
        energy = match[0]["max_energy_error"] if match else math.nan
        collision = max(abs(t_d / t_ref - 1.0), abs(e_d - e_ref))
        error = max(collision, energy) if math.isfinite(energy) else collision
        rate_dev = (
            (r.discharge_rate - ref.discharge_rate) / ref.discharge_rate
            if ref is not None and r.status == "ok" and ref.discharge_rate > 0
            else math.nan
        )
        rows.append(
            {
                "integrator": r.integrator,
                "dtype": r.dtype,
                "dt": r.dt,
                "steps_per_collision": spc,
                "status": r.status,
                "cost_wall_s_per_sim_s": r.wall_s_per_simulated_s,
                "us_per_particle_step": r.us_per_particle_step,
                "collision_error": collision if r.status == "ok" else math.nan,
                "gas_energy_error": energy,
                "error": error if r.status == "ok" else math.nan,
                "energy_drift_per_s": drift,
                "discharge_rate": r.discharge_rate,
                "discharge_rate_err": r.discharge_rate_err,
                "discharge_rate_deviation": rate_dev,
                "packing_fraction": r.packing_fraction,
                "packing_fraction_err": r.packing_fraction_err,
                "reference": ref is not None and r is ref,
            }
        )
    flags = pareto_front([(row["cost_wall_s_per_sim_s"], row["error"]) for row in rows])
    for row, flag in zip(rows, flags, strict=True):
        row["pareto"] = flag
    return rows


def fmt(x: float, spec: str = ".3g") -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def write_markdown(
    path: Path,
    meta: dict[str, Any],
    two: list[dict[str, Any]],
    gas: list[dict[str, Any]],
    runs: list[HopperRun],
    pareto: list[dict[str, Any]],
) -> None:
    """docs/pareto.md: the Pareto table first, then the three studies behind it."""
    out = [
        "# Speed against accuracy",
        "",
        f"Written by `python benchmarks/accuracy.py{' --quick' if meta['quick'] else ''}` "
        f"on {meta['date']} ({meta['machine']}); wall times are from that run only.",
        "",
        "## Pareto table: cost against error (the paper's model)",
        "",
        f"Cost: wall seconds per simulated second of the {meta['hopper_n']}-particle hopper "
        "(flowing, from its settled pile). Collision error: the larger of the contact-time "
        "and restitution errors of a head-on collision at 1 d0/s with the dashpot at "
        f"G = {G_DAMPED} (against a fine ODE solution) at the same dt. Gas error: the largest "
        f"|E − E0|/E0 of the elastic gas over {meta['gas_seconds']:g} s at the same dt. "
        "Error: the larger of the two; **bold**: on the Pareto front of cost against error. "
        "Discharge rate and packing fraction (window 0.15 H to 0.45 H) of the same hopper "
        "run, ± one standard error; deviation against the finest stable run (*ref*). "
        '(float32): `[numerics] dtype = "float32"`, the contacts in single precision.',
        "",
        "| integrator | dt | steps/collision | cost (s/s) | µs/particle-step | collision error "
        "| gas error | energy drift /s | discharge rate (1/s) | rate deviation "
        "| packing fraction |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in sorted(pareto, key=lambda r: (r["cost_wall_s_per_sim_s"], r["integrator"])):
        label = method(r["integrator"], r["dtype"])
        name = f"**{label}**" if r["pareto"] else label
        if r["reference"]:
            name += " *ref*"
        if r["status"] != "ok":
            ran = not r["status"].startswith("refused")
            cost = fmt(r["cost_wall_s_per_sim_s"]) if ran else "—"
            per_step = fmt(r["us_per_particle_step"]) if ran else "—"
            out.append(
                f"| {name} | {r['dt']:g} | {r['steps_per_collision']:.0f} | "
                f"{cost} | {per_step} | "
                f"{r['status'].split(':')[0]} | {fmt(r['gas_energy_error'], '.2e')} | "
                f"{fmt(r['energy_drift_per_s'], '.2e')} | — | — | — |"
            )
            continue
        out.append(
            f"| {name} | {r['dt']:g} | {r['steps_per_collision']:.0f} | "
            f"{fmt(r['cost_wall_s_per_sim_s'])} | {fmt(r['us_per_particle_step'])} | "
            f"{fmt(r['collision_error'], '.2e')} | {fmt(r['gas_energy_error'], '.2e')} | "
            f"{fmt(r['energy_drift_per_s'], '+.2e')} | "
            f"{fmt(r['discharge_rate'])} ± {fmt(r['discharge_rate_err'], '.2g')} | "
            f"{fmt(r['discharge_rate_deviation'], '+.1%')} | "
            f"{fmt(r['packing_fraction'], '.4f')} ± {fmt(r['packing_fraction_err'], '.1g')} |"
        )
    out += [
        "",
        "## Force models (velocity Verlet, dt = 2e-4)",
        "",
        "| model | cost (s/s) | µs/particle-step | discharge rate (1/s) | packing fraction "
        "| status |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in runs:
        if r.study == "model":
            out.append(
                f"| {r.model} | {fmt(r.wall_s_per_simulated_s)} | {fmt(r.us_per_particle_step)} "
                f"| {fmt(r.discharge_rate)} ± {fmt(r.discharge_rate_err, '.2g')} | "
                f"{fmt(r.packing_fraction, '.4f')} ± {fmt(r.packing_fraction_err, '.1g')} | "
                f"{r.status.split(':')[0]} |"
            )
    out += [
        "",
        "## Two bodies: error against steps per collision (head-on, 1 d0/s)",
        "",
        "Elastic Hertz against t_c = 3.21807 (m_eff/Y)^(2/5) v^(-1/5) (ODE) and e = 1; damped "
        f"(G = {G_DAMPED}) against the ODE (e = {two[0]['reference_damped_restitution']:.5f}; "
        "DESIGN.md's table: 0.833).",
        "",
        "| integrator | steps/collision | t_c error | e − 1 | damped t_c error | damped e error |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in two:
        out.append(
            f"| {method(r['integrator'], r['dtype'])} | {r['steps_per_collision']:g} | "
            f"{fmt(r['contact_time_error'], '+.2e')} | "
            f"{fmt(r['elastic_restitution_error'], '+.2e')} | "
            f"{fmt(r['damped_contact_time_error'], '+.2e')} | "
            f"{fmt(r['damped_restitution_error'], '+.2e')} |"
        )
    out += [
        "",
        f"## Elastic gas: energy drift against dt ({meta['gas_seconds']:g} s, 80 discs)",
        "",
        "| integrator | dt | steps/collision | drift per s | largest |ΔE|/E | cost (s/s) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in gas:
        status = "" if r["status"] == "ok" else f" ({r['status']})"
        out.append(
            f"| {method(r['integrator'], r['dtype'])} | {r['dt']:g} | "
            f"{fmt(r['steps_per_collision'], '.1f')} | "
            f"{fmt(r['energy_drift_per_s'], '+.2e')}{status} | {fmt(r['max_energy_error'], '.2e')}"
            f" | {fmt(r['wall_s_per_simulated_s'])} |"
        )
    out.append("")
    path.write_text("\n".join(out))


def write_plot(
    path: Path, two: list[dict[str, Any]], gas: list[dict[str, Any]], pareto: list
) -> None:
    """docs/pareto.png: collision error against steps per collision, energy drift against
    dt, and the Pareto plot of hopper cost against collision error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = [(i, "float64") for i in INTEGRATORS] + [("velocity_verlet", "float32")]
    colours = dict(zip(methods, ("C0", "C1", "C2", "C3"), strict=True))

    def of(rows: list[dict[str, Any]], key: tuple[str, str]) -> list[dict[str, Any]]:
        return [r for r in rows if (r["integrator"], r["dtype"]) == key]

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    ax = axes[0]
    for integ in methods:
        rows = of(two, integ)
        x = [r["steps_per_collision"] for r in rows]
        ax.loglog(
            x,
            [abs(r["contact_time_error"]) + 1e-16 for r in rows],
            "o-",
            c=colours[integ],
            label=f"{method(*integ)}: t_c",
        )
        ax.loglog(
            x,
            [abs(r["damped_restitution_error"]) + 1e-16 for r in rows],
            "s--",
            c=colours[integ],
            label=f"{method(*integ)}: e (G={G_DAMPED})",
        )
    ax.set_xlabel("steps per collision")
    ax.set_ylabel("|relative error|")
    ax.set_title("(a) two bodies, head-on")
    ax.legend(fontsize=7)
    ax = axes[1]
    for integ in methods:
        rows = [r for r in of(gas, integ) if r["status"] == "ok"]
        ax.loglog(
            [r["dt"] for r in rows],
            [abs(r["energy_drift_per_s"]) + 1e-16 for r in rows],
            "o-",
            c=colours[integ],
            label=method(*integ),
        )
        bad = [r for r in of(gas, integ) if r["status"] != "ok"]
        for r in bad:
            ax.axvline(r["dt"], c=colours[integ], ls=":", lw=1)
    ax.set_xlabel("dt (s)")
    ax.set_ylabel("|energy drift| per s")
    ax.set_title("(b) elastic gas (dotted: unstable)")
    ax.legend(fontsize=7)
    ax = axes[2]
    for integ in methods:
        rows = [r for r in of(pareto, integ) if r["status"] == "ok"]
        ax.loglog(
            [r["cost_wall_s_per_sim_s"] for r in rows],
            [r["collision_error"] for r in rows],
            "o",
            c=colours[integ],
            label=method(*integ),
        )
        for r in rows:
            ax.annotate(
                f"{r['dt']:g}",
                (r["cost_wall_s_per_sim_s"], r["collision_error"]),
                fontsize=6,
                xytext=(3, 3),
                textcoords="offset points",
            )
    front = sorted((r for r in pareto if r["pareto"]), key=lambda r: r["cost_wall_s_per_sim_s"])
    if front:
        ax.plot(
            [r["cost_wall_s_per_sim_s"] for r in front],
            [r["collision_error"] for r in front],
            "k-",
            lw=0.8,
            label="Pareto front",
        )
    ax.set_xlabel("hopper cost: wall s per simulated s")
    ax.set_ylabel("error: max(collision, gas |ΔE|/E)")
    ax.set_title("(d) cost against error (labels: dt)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# -- main ---------------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    """Run the studies and write pareto.md, pareto.png and accuracy.json to --out."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs"), help="output folder")
    parser.add_argument("--quick", action="store_true", help="a smoke run at toy sizes")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    warnings.simplefilter("ignore", RuntimeWarning)
    quick = args.quick
    spcs = [10, 50] if quick else [5, 10, 20, 50, 100, 200]
    gas_dts = [1e-4, 4e-4] if quick else [5e-5, 1e-4, 2e-4, 4e-4, 8e-4]
    gas_seconds = 0.1 if quick else 1.0
    hopper_n = 200 if quick else 1500
    hopper_seconds = 1.2 if quick else 3.0
    dts = (
        {"velocity_verlet": [2e-4], "gear5": [1e-4]}
        if quick
        else {
            "velocity_verlet": [5e-5, 1e-4, 2e-4, 4e-4],
            "semi_implicit_euler": [1e-4, 2e-4, 4e-4],
            "gear5": [5e-5, 1e-4, 2e-4],
        }
    )
    models = ["hertz", "paper"] if quick else list(hoppers.FORCE_MODELS)
    start = time.perf_counter()
    print("(a) two bodies", flush=True)
    two = two_bodies(spcs)
    print("(b) elastic gas", flush=True)
    float32_dts = [2e-4] if quick else FLOAT32_DTS
    gas = elastic_gas(gas_dts, gas_seconds, [1e-4] if quick else FLOAT32_DTS)
    print(f"(c) hopper, N = {hopper_n}", flush=True)
    runs = hopper_study(hopper_n, hopper_seconds, dts, models, float32_dts)
    print("(d) Pareto", flush=True)
    pareto = pareto_rows(runs, gas)
    meta = {
        "quick": quick,
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "hopper_n": hopper_n,
        "hopper_seconds": hopper_seconds,
        "gas_seconds": gas_seconds,
        "wall_s": time.perf_counter() - start,
    }
    write_markdown(args.out / "pareto.md", meta, two, gas, runs, pareto)
    write_plot(args.out / "pareto.png", two, gas, pareto)
    record = {
        "meta": meta,
        "two_bodies": two,
        "elastic_gas": gas,
        "hopper": [asdict(r) for r in runs],
        "pareto": pareto,
    }
    (args.out / "accuracy.json").write_text(json.dumps(record, indent=1, default=str))
    print(f"wrote {args.out}/pareto.md, pareto.png, accuracy.json in {meta['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
