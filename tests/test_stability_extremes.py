"""Stability at the extremes: stiffness, time step, friction, damping, polydispersity, size,
particle count and overlapping starts.

The contract under test: every case either runs correctly, or stops early with an
``InstabilityError`` (a reason, the step, a finite positive suggested dt) or a
``SceneError`` (the field and the reason); no output ever holds a NaN or an infinity.
Where a run is refused for its time step, the suggested dt is tried and must run.

Stability limits are measured on a disc held between two line walls by two Hooke springs
(omega = sqrt(2 k / m), the pre-flight's own m_eff = m/2 and stiffness k give the same
omega), by bisection on omega dt: a run is unstable when its oscillation amplitude grows by
more than 1.5x between the first and the last quarter of 1,200 steps.
"""

from __future__ import annotations

import math
import re
import warnings
from math import comb
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from granflow_builtins.integrators import Gear5

import granflow
from granflow.cli import main

INTEGRATORS = ["velocity_verlet", "semi_implicit_euler", "gear5"]
PAPER = {
    "hertz": {"Y": 1e6},
    "normal_dashpot": {"gamma": 500.0},
    "viscous_shear": {"gamma_s": 100.0},
    "cundall": {"k_s": 1000.0, "mu": 0.5},
}
HERTZ_TIME = 3.2181
PRELOAD = 0.01  # overlap of each oscillator spring at rest, d0
START = 1e-4  # the oscillator's initial displacement, d0


# -- helpers ------------------------------------------------------------------------------
def scene(**tables: Any) -> granflow.Scene:
    """A scene from tables; [scene] defaults to dt = 2e-4, one step, g = 10."""
    data: dict[str, Any] = {k: v for k, v in tables.items()}
    data.setdefault("scene", {})
    data["scene"].setdefault("dt", 2e-4)
    data["scene"].setdefault("steps", 1)
    return granflow.Scene(data)


def assert_finite_summary(summary: dict[str, Any]) -> None:
    """Every number in a summary is finite."""
    for key, value in summary.items():
        if isinstance(value, int | float) and not isinstance(value, bool):
            assert math.isfinite(value), f"summary {key} = {value}"


def assert_finite_state(sim: granflow.Simulation) -> None:
    s = sim.state
    assert np.isfinite(s.pos).all() and np.isfinite(s.vel).all() and np.isfinite(s.acc).all()


def outcome(sc: granflow.Scene, steps: int) -> tuple[str, Any, granflow.Simulation | None]:
    """Run ``sc`` for ``steps``: ("ok", summary, sim), ("unstable", error, sim) or
    ("scene", error, None), checking each against the contract."""
    try:
        sim = granflow.Simulation(sc)
    except granflow.SceneError as exc:
        assert exc.field and exc.reason
        return "scene", exc, None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            sim.run(steps)
            summary = sim.finish()
    except granflow.InstabilityError as exc:
        assert exc.reason and exc.step >= 0
        if exc.suggested_dt is None:  # dt is not the cause, and the message says what is
            assert "no smaller dt cures" in exc.reason, exc.reason
        else:
            assert math.isfinite(exc.suggested_dt) and exc.suggested_dt > 0
        assert_finite_summary(sim.summary())
        return "unstable", exc, sim
    assert_finite_summary(summary)
    assert_finite_state(sim)
    return "ok", summary, sim


def outcome_warned(sc: granflow.Scene, steps: int) -> tuple[str, Any, granflow.Simulation | None]:
    """``outcome`` letting RuntimeWarnings through to the caller."""
    sim = granflow.Simulation(sc)
    try:
        sim.run(steps)
        summary = sim.finish()
    except granflow.InstabilityError as exc:
        assert exc.reason and exc.suggested_dt is not None and exc.suggested_dt > 0
        assert_finite_summary(sim.summary())
        return "unstable", exc, sim
    assert_finite_summary(summary)
    assert_finite_state(sim)
    return "ok", summary, sim


def refused_for_dt(exc: granflow.InstabilityError) -> bool:
    return exc.step == 0 and "stable limit" in exc.reason


def retry_at_suggestion(sc: granflow.Scene, exc: granflow.InstabilityError, steps: int) -> None:
    """A run refused for its dt runs at the suggested dt."""
    kind, result, _ = outcome(sc.with_overrides(**{"scene.dt": exc.suggested_dt}), steps)
    assert kind == "ok", f"still {kind} at the suggested dt {exc.suggested_dt:.3g}: {result}"


def box(side: float) -> list[dict[str, Any]]:
    h = 0.5 * side
    c = [[-h, 0.0], [h, 0.0], [h, side], [-h, side]]
    return [{"a": c[k], "b": c[(k + 1) % 4]} for k in range(4)]


def small_pile(**overrides: Any) -> granflow.Scene:
    """24 discs (w = 0.1) poured from at most 4.6 d0 into a 14 d0 line-wall box under
    gravity, the paper's model: they land within 0.9 s (4,500 steps of 2e-4) and settle
    into a two-layer pile."""
    sc = scene(
        scene={"seed": 3},
        walls={"model": "line_wall", "segments": box(14.0)},
        particles={"count": 24, "width": 0.1, "region": [-6.4, 6.4, 0.6, 4.6]},
        forces=PAPER,
    )
    return sc.with_overrides(**overrides) if overrides else sc


PILE_STEPS = 6000  # 1.2 s at dt = 2e-4: poured, landed and settling


def hex_pile(integrator: str, rows: int = 6, per_row: int = 10) -> granflow.Scene:
    """A resting hexagonal pile of d0 discs (rows of 10 and 9, pitch 1.0005 d0) on the floor
    of a line-wall box just wide enough, the paper's model, dt = 2e-4."""
    pitch = 1.0005
    pos = []
    for r in range(rows):
        count = per_row - r % 2
        x0 = -0.5 * (per_row - 1) * pitch + 0.5 * pitch * (r % 2)
        pos += [[x0 + k * pitch, 0.5 + r * pitch * math.sqrt(3) / 2] for k in range(count)]
    h = 0.5 * per_row * pitch
    segments = [
        {"a": [-h, 0.0], "b": [h, 0.0]},
        {"a": [h, 0.0], "b": [h, 20.0]},
        {"a": [-h, 20.0], "b": [-h, 0.0]},
    ]
    return scene(
        walls={"model": "line_wall", "segments": segments},
        particles={"positions": pos},
        forces=PAPER,
        integrator={"name": integrator},
    )


def oscillator(integrator: str, omega_dt: float, k: float = 1e5, **extra: Any) -> granflow.Scene:
    """A d0 disc between two vertical line walls 0.98 d0 apart (both Hooke contacts
    preloaded by 0.01 d0), displaced by 1e-4 d0, no gravity: omega = sqrt(2 k / m)."""
    omega = math.sqrt(2.0 * k)
    gap = 0.5 - PRELOAD
    segments = [{"a": [-gap, -5.0], "b": [-gap, 5.0]}, {"a": [gap, -5.0], "b": [gap, 5.0]}]
    forces: dict[str, Any] = {"hooke": {"k": k}} | extra.pop("forces", {})
    return scene(
        scene={"dt": omega_dt / omega, "gravity": 0.0},
        walls={"model": "line_wall", "segments": segments},
        particles={"positions": [[START, 0.0]], "start_overlap": 2 * PRELOAD},
        forces=forces,
        integrator={"name": integrator},
        stability={"preflight": "off", "check_every": 10**9},
        **extra,
    )


def grows(sc: granflow.Scene, steps: int = 1200) -> bool:
    """True when the oscillation amplitude grows by more than 1.5x from the first to the
    last quarter of the run, or reaches half the springs' preload (past it a contact would
    open and the growth saturate), or turns non-finite."""
    sim = granflow.Simulation(sc)
    sim.start()
    amplitude = []
    for _ in range(steps):
        sim.run(1)
        amplitude.append(abs(complex(sim.state.pos[0])))
    a = np.asarray(amplitude)
    if not np.isfinite(a).all():
        return True
    quarter = steps // 4
    return bool(a.max() > 0.5 * PRELOAD or a[-quarter:].max() > 1.5 * a[:quarter].max())


def measured_limit(
    integrator: str, lo: float = 0.05, hi: float = 3.0, dtype: str = "float64"
) -> float:
    """Largest omega dt (within 1 %) at which the oscillator does not grow, its contacts in
    precision ``dtype``."""
    while hi - lo > 0.01 * lo:
        mid = 0.5 * (lo + hi)
        sc = oscillator(integrator, mid, numerics={"dtype": dtype})
        lo, hi = (lo, mid) if grows(sc) else (mid, hi)
    return lo


def preflight_limit(integrator: str) -> float:
    """omega dt at the pre-flight's dt_limit for the oscillator (omega of the estimate)."""
    sim = granflow.Simulation(oscillator(integrator, 0.1))
    return sim.preflight.dt_limit * math.sqrt(2.0 * 1e5)


# -- measured stability limits against the pre-flight estimate ------------------------------
@pytest.mark.parametrize("integrator", ["velocity_verlet", "semi_implicit_euler", "gear5"])
def test_preflight_limit_is_measured_limit(integrator: str) -> None:
    """The pre-flight's limit is never more optimistic than the measured limit (1 % bisection
    tolerance and 1 % slack); for the two symplectic schemes it is also within 10 % of it.
    gear5 grows only slowly between its amplification bound (omega dt = 0.313) and the
    1,200-step measurement (0.55); its pre-flight takes the bound. Measured here: velocity
    Verlet 2.00, semi-implicit Euler 2.00, gear5 0.55."""
    measured = measured_limit(integrator)
    estimate = preflight_limit(integrator)
    assert estimate <= 1.02 * measured, (measured, estimate)
    if integrator != "gear5":
        assert estimate >= 0.9 * measured, (measured, estimate)


def gear5_amplification(omega_dt: float) -> float:
    """Spectral radius of one gear5 step on x'' = -omega^2 x, from the plugin's own
    coefficients (scaled variables x, v dt, and r2..r5)."""
    pascal = np.array([[comb(j, i) for j in range(6)] for i in range(6)], float)
    c = np.asarray(Gear5.COEFFS)
    e = np.zeros(6)
    e[0], e[2] = -0.5 * omega_dt**2, -1.0  # delta = dt^2 a / 2 - r2 of the prediction
    step = (np.eye(6) + np.outer(c, e)) @ pascal
    return float(np.abs(np.linalg.eigvals(step)).max())


def test_gear5_amplification_matrix_agrees_with_simulation() -> None:
    """The matrix reproduces the simulated gear5 oscillator: at omega dt = 0.8 the peak
    amplitude of steps 300-330 is rho^300 times (within 10 %) that of steps 0-30."""
    rho = gear5_amplification(0.8)
    sim = granflow.Simulation(oscillator("gear5", 0.8))
    sim.start()
    trace = []
    for _ in range(330):
        sim.run(1)
        trace.append(abs(complex(sim.state.pos[0])))
    growth = max(trace[300:]) / max(trace[:30])
    assert growth == pytest.approx(rho**300, rel=0.1)


def test_gear5_stability_limit_is_within_its_stable_region() -> None:
    """At omega dt = Gear5.stability_limit one step amplifies by at most 1 + 1e-3 (a weak
    growth that 50-step collisions and any damping absorb)."""
    assert gear5_amplification(Gear5.stability_limit) <= 1.0 + 1e-3


# -- dt from 1e-6 to past the limit -----------------------------------------------------------
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("fraction", [None, 0.5, 0.9, 1.1, 3.0])
def test_dt_sweep(integrator: str, fraction: float | None) -> None:
    """dt = 1e-6 (``None``) and 0.5, 0.9, 1.1, 3 times the pre-flight's dt_limit on the
    oscillator, with the pre-flight refusing: below the limit the run completes with the
    amplitude bounded (<= 3x its start: the schemes' invariant ellipse stretches x by
    1 / sqrt(1 - (omega dt / 2)^2), 2.3 at 0.9 x the limit), above it is refused at step 0
    with a suggested dt below the limit; with the pre-flight off it must stop or stay
    finite, never NaN."""
    limit = preflight_limit(integrator)
    omega_dt = 1e-6 * math.sqrt(2e5) if fraction is None else fraction * limit
    sc = oscillator(integrator, omega_dt).with_overrides(
        **{"stability.preflight": "refuse", "stability.check_every": 100}
    )
    kind, result, sim = outcome(sc, 1000)
    if fraction is None or fraction < 1:
        assert kind == "ok", result
        assert abs(complex(sim.state.pos[0])) <= 3.0 * START
    else:
        assert kind == "unstable" and refused_for_dt(result), result
        assert result.suggested_dt < sc.dt
        assert sim.preflight.dt_limit is not None and result.suggested_dt < sim.preflight.dt_limit
        kind, result, _ = outcome(sc.with_overrides(**{"stability.preflight": "off"}), 1000)
        assert kind in ("ok", "unstable")


def test_pile_runs_at_preflight_dt_limit() -> None:
    """The poured pile (paper's model, velocity Verlet) runs 1.2 s at 0.9 x the pre-flight's
    dt_limit, with every contact's overlap under 0.1 d0."""
    probe = granflow.Simulation(small_pile())
    dt = 0.9 * probe.preflight.dt_limit
    kind, result, _ = outcome(small_pile(**{"scene.dt": dt}), round(1.2 / dt))
    assert kind == "ok", result
    assert result["max_overlap_ratio"] < 0.1


def test_gear5_is_refused_at_the_papers_dt_and_holds_at_its_suggestion() -> None:
    """gear5 with the paper's dashpot (gamma = 500) at the paper's dt = 2e-4 (gamma dt =
    0.1) blows up on a resting hexagonal pile (57 d0 discs; with the pre-flight off it stops
    at step 700 on an overlap of 0.37 d0), so the pre-flight refuses it; at the suggested dt
    the pile stays at rest for 0.6 s (speeds below 1e-2 d0/s, overlaps under 0.01 d0)."""
    sc = hex_pile("gear5")
    off = sc.with_overrides(**{"stability.preflight": "off"})
    kind, result, _ = outcome(off, 3000)
    assert kind == "unstable", result
    kind, result, _ = outcome(sc, 3000)
    assert kind == "unstable" and refused_for_dt(result), result
    slower = sc.with_overrides(**{"scene.dt": result.suggested_dt})
    kind, result, sim = outcome(slower, round(0.6 / slower.dt))
    assert kind == "ok", result
    assert result["max_overlap_ratio"] < 0.01
    assert float(np.abs(sim.state.vel).max()) < 1e-2


def test_hex_pile_rests_with_velocity_verlet() -> None:
    """The same pile with velocity Verlet: at rest after 3,000 steps (speeds < 1e-3 d0/s;
    measured 2e-5), overlaps under 0.01 d0 (measured 2.3e-3)."""
    kind, result, sim = outcome(hex_pile("velocity_verlet"), 3000)
    assert kind == "ok", result
    assert result["max_overlap_ratio"] < 0.01
    assert float(np.abs(sim.state.vel).max()) < 1e-3


# -- numbers in messages -------------------------------------------------------------------
NUMBER = r"([0-9][0-9.]*(?:e[+-]?[0-9]+)?)"


def test_a_dt_just_past_the_limit_prints_two_different_numbers() -> None:
    """dt 0.02 % past the pre-flight's limit: the refusal prints dt and the limit with the
    digits that tell them apart, and by how much dt is over."""
    omega_dt = 1.0002 * preflight_limit("velocity_verlet")
    sc = oscillator("velocity_verlet", omega_dt).with_overrides(**{"stability.preflight": "refuse"})
    kind, result, _ = outcome(sc, 10)
    assert kind == "unstable" and refused_for_dt(result), result
    found = re.search(rf"dt = {NUMBER} exceeds the estimated stable limit {NUMBER}", result.reason)
    assert found, result.reason
    dt, limit = found.groups()
    assert dt != limit and float(dt) > float(limit), result.reason
    assert "0.02 %" in result.reason


def test_the_suggested_dt_is_printed_beside_the_present_one() -> None:
    """The hint gives the present dt too, each with the digits that tell them apart."""
    error = granflow.InstabilityError(7, "a reason", 0.0013301, "a basis", dt=0.0013304)
    found = re.search(rf"try dt <= {NUMBER} instead of {NUMBER}", str(error))
    assert found, str(error)
    suggested, present = found.groups()
    assert float(suggested) < float(present), str(error)


def test_a_run_stopped_for_its_dt_names_its_dt() -> None:
    """The free fall past half the skin per step: the hint says 'instead of 0.002'."""
    kind, result, _ = outcome(falling_disc(2e-3), 4000)
    assert kind == "unstable" and "instead of 0.002 " in str(result), result


def test_steps_per_collision_just_under_ten_are_not_printed_as_ten() -> None:
    """9.96 steps per collision is warned of as 9.96, not as 10.0 against a wish for 10."""
    probe = granflow.Simulation(small_pile())
    dt = probe.preflight.collision_time / 9.96
    with pytest.warns(RuntimeWarning, match=r"only 9\.96 steps per collision"):
        granflow.Simulation(small_pile(**{"scene.dt": dt})).check_preflight()


def test_a_start_overlap_just_past_the_allowed_one_prints_two_different_numbers() -> None:
    """A pair overlapping by 0.020001 of a diameter where 0.02 is allowed: the refusal prints
    the overlap and the allowance so that they differ."""
    kind, result, _ = outcome(placed_pair(0.020001, start_overlap=0.02), 10)
    assert kind == "scene", result
    found = re.search(rf"overlap by {NUMBER} of.*start_overlap = {NUMBER}", result.reason)
    assert found, result.reason
    overlap, allowed = found.groups()
    assert overlap != allowed and float(overlap) > float(allowed), result.reason


# -- stiffness -----------------------------------------------------------------------------------
@pytest.mark.parametrize("Y", [1e3, 1e4, 1e6, 1e8, 1e9, 1e10])
def test_stiffness_range(Y: float) -> None:  # noqa: N803 - the paper's symbol
    """Y from 1e3 to 1e10 at dt = 2e-4, 1.2 s. Soft piles run (or stop on the overlap check);
    stiff ones either run with a warning (fewer than 10 steps per collision, still within
    the linear limit omega dt < 2) or are refused by the pre-flight, whose suggested dt
    then runs. Y = 1e10 leaves under one step per collision: refused."""
    sc = small_pile(**{"forces.hertz.Y": Y})
    spc = granflow.Simulation(sc).preflight.steps_per_collision
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        kind, result, _ = outcome_warned(sc, PILE_STEPS)
    if kind == "unstable" and refused_for_dt(result):
        retry_at_suggestion(sc, result, 200)
    elif kind == "unstable":
        assert Y <= 1e3 and "overlap" in result.reason, result
    else:
        assert kind == "ok", result
        assert (spc < 10) == any("steps per collision" in str(w.message) for w in caught)
    if Y >= 1e10:
        assert kind == "unstable" and refused_for_dt(result), (kind, result)
    if Y <= 1e6:
        assert kind != "unstable" or "overlap" in result.reason


# -- friction --------------------------------------------------------------------------------
def slope(alpha_deg: float, mu: float) -> granflow.Scene:
    """A d0 disc resting on a line wall inclined at alpha (its static Hertz overlap)."""
    a = math.radians(alpha_deg)
    down = complex(math.cos(a), -math.sin(a))
    normal = complex(math.sin(a), math.cos(a))
    start = (0.5 - (10.0 * math.cos(a) / 1e6) ** (2 / 3)) * normal
    ends = (-50.0 * down, 50.0 * down)
    forces = dict(PAPER, cundall={"k_s": 1000.0, "mu": mu})
    return scene(
        scene={"dt": 1e-4},
        walls={
            "model": "line_wall",
            "segments": [{"a": [ends[0].real, ends[0].imag], "b": [ends[1].real, ends[1].imag]}],
        },
        particles={"positions": [[start.real, start.imag]], "start_overlap": 0.01},
        forces=forces,
    )


@pytest.mark.parametrize("mu", [0.0, 10.0])
def test_friction_extremes_on_a_slope(mu: float) -> None:
    """On a 40 degree slope, mu = 0 slides at g sin(alpha) (within 1 % after 0.5 s) and
    mu = 10 sticks: at rest (|v| < 1e-3) after stretching its Cundall spring by the static
    m g sin(alpha) / k_s = 6.4e-3 d0 (moved at most 1.5 times that); both finite."""
    alpha = 40.0
    sc = slope(alpha, mu)
    sim = granflow.Simulation(sc)
    start = complex(sim.state.pos[0])
    sim.run(5000)
    assert_finite_summary(sim.finish())
    a = math.radians(alpha)
    down = complex(math.cos(a), -math.sin(a))
    speed = (complex(sim.state.vel[0]) * down.conjugate()).real
    moved = abs(complex(sim.state.pos[0]) - start)
    if mu == 0.0:
        assert speed == pytest.approx(10.0 * math.sin(a) * sim.time, rel=0.01)
    else:
        assert abs(speed) < 1e-3
        assert moved < 1.5 * 10.0 * math.sin(a) / 1000.0


@pytest.mark.parametrize("mu", [0.0, 10.0])
def test_friction_extremes_in_a_pile(mu: float) -> None:
    """The poured pile runs with mu = 0 and mu = 10 (finite, overlaps under the check)."""
    kind, result, _ = outcome(small_pile(**{"forces.cundall.mu": mu}), PILE_STEPS)
    assert kind == "ok", result
    assert 0 < result["max_overlap_ratio"] < 0.1


# -- damping ---------------------------------------------------------------------------------
def test_no_damping_is_elastic() -> None:
    """gamma = 0: a head-on Hertz collision at 50 steps keeps e = 1 within 1e-3."""
    sc = scene(
        scene={"dt": 1e-5, "gravity": 0.0},
        particles={"positions": [[-0.51, 0.0], [0.51, 0.0]], "velocities": [[0.5, 0], [-0.5, 0]]},
        forces={"hertz": {"Y": 1e6}, "normal_dashpot": {"gamma": 0.0}},
    )
    sim = granflow.Simulation(sc)
    sim.run(4000)
    assert_finite_summary(sim.finish())
    v = complex(sim.state.vel[1] - sim.state.vel[0]).real
    assert v == pytest.approx(1.0, abs=1e-3)


def resting_disc(
    integrator: str, gamma_dt: float, dt: float = 2e-4, dtype: str = "float64"
) -> granflow.Scene:
    """A d0 disc on a floor line wall under gravity, soft Hooke spring (k = 100: static
    overlap 0.1 d0, omega dt = 2e-3) and a dashpot of gamma = gamma_dt / dt: one contact,
    always shut, whose velocity decays at rate gamma. Displaced by 1e-4 d0; the contact in
    precision ``dtype``."""
    return scene(
        scene={"dt": dt},
        walls={"model": "line_wall", "segments": [{"a": [-5.0, 0.0], "b": [5.0, 0.0]}]},
        particles={"positions": [[0.0, 0.4 + START]], "start_overlap": 0.15},
        forces={"hooke": {"k": 100.0}, "normal_dashpot": {"gamma": gamma_dt / dt}},
        integrator={"name": integrator},
        numerics={"dtype": dtype},
        stability={"preflight": "off", "check_every": 10**9},
    )


def grows_from(sc: granflow.Scene, rest: complex, steps: int = 1200) -> bool:
    """``grows`` for an oscillation about ``rest``."""
    sim = granflow.Simulation(sc)
    sim.start()
    a = []
    for _ in range(steps):
        sim.run(1)
        a.append(abs(complex(sim.state.pos[0]) - rest))
    arr = np.asarray(a)
    quarter = steps // 4
    if not np.isfinite(arr).all():
        return True
    return bool(arr.max() > 0.5 * PRELOAD or arr[-quarter:].max() > 1.5 * arr[:quarter].max())


def damping_limit(integrator: str, contacts: int, dtype: str = "float64") -> float:
    """Largest gamma dt (within 1 %) at which the damped disc does not grow: one contact
    (``resting_disc``) or two (the oscillator, omega dt = 0.05, with a dashpot), in
    precision ``dtype``."""
    lo, hi = 0.02, 4.0
    while hi - lo > 0.01 * lo:
        mid = 0.5 * (lo + hi)
        if contacts == 1:
            unstable = grows_from(resting_disc(integrator, mid, dtype=dtype), 0.4j)
        else:
            dt = 0.05 / math.sqrt(2e5)
            dashpot = {"normal_dashpot": {"gamma": mid / dt}}
            sc = oscillator(integrator, 0.05, forces=dashpot, numerics={"dtype": dtype})
            unstable = grows(sc)
        lo, hi = (lo, mid) if unstable else (mid, hi)
    return lo


@pytest.mark.parametrize("integrator", ["velocity_verlet", "semi_implicit_euler", "gear5"])
def test_damping_limit_matches_preflight(integrator: str) -> None:
    """The pre-flight's damping limit, damping_limit / (3 gamma) for a particle with six
    dashpot contacts in a dense packing, is never more optimistic than the measured limit
    with one or two contacts, and no more than three times cautious against one contact.
    Measured: velocity Verlet and semi-implicit Euler gamma dt = 2.0 (one contact), 1.0
    (two); gear5 0.17 (one), 0.083 (two)."""
    sim = granflow.Simulation(resting_disc(integrator, 1.0))
    estimate = sim.preflight.dt_limit * 1.0 / sim.dt  # gamma dt at the pre-flight limit
    one, two = damping_limit(integrator, 1), damping_limit(integrator, 2)
    assert estimate <= 1.02 * two <= 1.02 * one, (one, two, estimate)
    assert estimate >= one / 3.0 * 0.98, (one, estimate)


@pytest.mark.parametrize("integrator", ["velocity_verlet", "semi_implicit_euler"])
@pytest.mark.parametrize("gamma_dt", [1.9, 2.1])
def test_damping_near_explicit_limit(integrator: str, gamma_dt: float) -> None:
    """gamma dt near 2 on one dashpot contact. With the pre-flight off, 1.9 decays (the
    displacement from rest ends below its start) and 2.1 stops early as unstable, never a
    NaN. The pre-flight, which allows 2 / 3 for a dense packing, refuses both at step 0
    with a suggested dt that runs."""
    sc = resting_disc(integrator, gamma_dt).with_overrides(
        **{"stability.preflight": "off", "stability.check_every": 100}
    )
    kind, result, sim = outcome(sc, 500)
    if gamma_dt < 2:
        assert kind == "ok", result
        assert abs(complex(sim.state.pos[0]) - 0.4j) < START
    else:
        assert kind == "unstable", result
    refused = sc.with_overrides(**{"stability.preflight": "refuse"})
    kind, result, _ = outcome(refused, 500)
    assert kind == "unstable" and refused_for_dt(result), result
    retry_at_suggestion(refused, result, 500)


# -- polydispersity --------------------------------------------------------------------------
@pytest.mark.parametrize("width", [0.0, 0.25, 0.5])
def test_polydispersity(width: float) -> None:
    """w up to 0.5 (diameters 0.1 to 2 d0): runs, or is refused for dt (the smallest
    particles collide fastest) with a suggestion that runs."""
    sc = small_pile(**{"particles.width": width})
    kind, result, _ = outcome(sc, PILE_STEPS)
    if kind == "unstable":
        assert refused_for_dt(result), result
        retry_at_suggestion(sc, result, 300)
    else:
        assert kind == "ok", result


def test_polydispersity_beyond_half_is_a_scene_error() -> None:
    """w = 0.6 is refused, naming the field."""
    with pytest.raises(granflow.SceneError) as info:
        small_pile(**{"particles.width": 0.6})
    assert info.value.field == "particles.width"


# -- particle size ---------------------------------------------------------------------------
@pytest.mark.parametrize("d0", [1e-3, 1.0, 1e3])
def test_very_small_and_very_large_particles(d0: float) -> None:
    """Two d0 discs meeting head-on at 1 d0/s (mass 1, Y = 1e6, no gravity), dt from the
    pre-flight's suggestion: the contact lasts 3.2181 (m_eff/Y)^(2/5) v^(-1/5) within 1 %
    and e = 1 within 1e-3, for d0 from 1e-3 to 1e3 (the skin is absolute: 0.2)."""
    v = d0
    particles = {
        "diameter": d0,
        "positions": [[-0.51 * d0, 0.0], [0.51 * d0, 0.0]],
        "velocities": [[0.5 * v, 0.0], [-0.5 * v, 0.0]],
        "diameters": [d0, d0],
    }
    base = scene(
        scene={"dt": 1.0, "gravity": 0.0}, particles=particles, forces={"hertz": {"Y": 1e6}}
    )
    probe = granflow.Simulation(base.with_overrides(**{"stability.preflight": "off"}))
    expected = HERTZ_TIME * (0.5 / 1e6) ** 0.4 * v**-0.2
    dt = expected / 50
    sim = granflow.Simulation(base.with_overrides(**{"scene.dt": dt}))
    assert probe.preflight.collision_time is not None
    sim.start()
    t_in = t_out = None
    for _ in range(round(4 * (0.02 * d0 / v) / dt) + 200):
        sim.run(1)
        xi = d0 - abs(complex(sim.state.pos[1] - sim.state.pos[0]))
        if t_in is None and xi > 0:
            t_in = sim.time
        elif t_in is not None and xi <= 0:
            t_out = sim.time
            break
    assert t_in is not None and t_out is not None
    assert t_out - t_in == pytest.approx(expected, rel=0.04)  # whole steps: 2 in 50
    e = complex(sim.state.vel[1] - sim.state.vel[0]).real / v  # it was -v before
    assert e == pytest.approx(1.0, abs=1e-3)
    assert_finite_summary(sim.finish())


# -- particle count --------------------------------------------------------------------------
@pytest.mark.parametrize("count", [0, 1])
def test_zero_and_one_particle_in_a_hopper(count: int) -> None:
    """The small hopper with 0 or 1 particle runs 15,000 steps (3 s); the one particle
    falls out (a free fall from the top takes 2.2 s)."""
    sc = granflow.load_scene("small_hopper", [f"particles.count={count}"])
    kind, result, _ = outcome(sc, 15_000)
    assert kind == "ok", result
    assert result["particles_remaining"] == 0
    assert result["particles_discharged"] == count


@pytest.mark.parametrize("count", [0, 1])
def test_zero_and_one_particle_without_walls(count: int) -> None:
    """No walls, 0 or 1 particle in a region: runs, finite."""
    sc = scene(particles={"count": count, "region": [0.0, 4.0, 0.0, 4.0]}, forces=PAPER)
    kind, result, _ = outcome(sc, 200)
    assert kind == "ok", result


# -- free fall and runaway energy ---------------------------------------------------------------
def falling_disc(dt: float) -> granflow.Scene:
    """A d0 disc falling freely from rest (no walls, nothing to hit), g = 10, skin 0.2 d0."""
    return scene(
        scene={"dt": dt}, particles={"positions": [[0.0, 0.0]]}, forces={"hertz": {"Y": 1e6}}
    )


def test_a_long_free_fall_is_not_unstable() -> None:
    """A free fall conserves its mechanical energy whatever its speed: 8 s at dt = 1e-3
    reaches 80 d0/s, 0.08 d0 a step (under half the skin), and runs."""
    kind, result, sim = outcome(falling_disc(1e-3), 8000)
    assert kind == "ok", result
    assert abs(complex(sim.state.vel[0])) == pytest.approx(80.0)


def test_a_fall_faster_than_the_neighbour_list_asks_for_the_dt_that_follows_it() -> None:
    """At dt = 2e-3 the disc passes half the skin per step (0.1 d0, 50 d0/s) after 5 s: the
    run stops saying so, and the dt it suggests moves the disc 80 % of half the skin per step
    at its speed, not a collision estimate."""
    kind, result, sim = outcome(falling_disc(2e-3), 4000)
    assert kind == "unstable", result
    assert "half the skin" in result.reason
    speed = abs(complex(sim.state.vel[0]))
    assert 50.0 < speed < 53.0
    assert result.suggested_dt == pytest.approx(0.8 * 0.1 / speed, rel=1e-9)


def test_energy_from_nowhere_is_caught_before_the_speed_limit() -> None:
    """Semi-implicit Euler at gamma dt = 2.1 on one dashpot contact (pre-flight off) pumps
    energy into the resting disc: kinetic 1.2 at step 150, 1.6e4 at step 200, still under
    half the skin per step (181 of 500 d0/s). The check at step 200 stops it for the energy
    it gained beyond gravity's work, with the pre-flight's dt."""
    sc = resting_disc("semi_implicit_euler", 2.1).with_overrides(**{"stability.check_every": 100})
    kind, result, sim = outcome(sc, 500)
    assert kind == "unstable", result
    assert result.step == 200 and "energy" in result.reason, result
    assert float(np.abs(sim.state.vel).max()) < 0.5 * 0.2 / sc.dt
    assert result.suggested_dt == pytest.approx(sim.preflight.suggested_dt)


def test_a_resumed_run_checks_energy_against_the_same_budget() -> None:
    """A checkpoint keeps the energy budget: resumed at step 100, the run above stops at step
    200 for the energy it gained, as the uninterrupted one does (a budget taken afresh at
    the resumption would count the gained energy in)."""
    sc = resting_disc("semi_implicit_euler", 2.1).with_overrides(**{"stability.check_every": 100})
    sim = granflow.Simulation(sc)
    sim.run(100)
    resumed = granflow.Simulation.from_checkpoint(sim.checkpoint())
    with pytest.raises(granflow.InstabilityError) as info:
        resumed.run(400)
    assert info.value.step == 200 and "energy" in info.value.reason, info.value


class Attraction(granflow.ForceLaw):
    """A constant attraction between touching particles: it gives energy to what it pulls
    together, so it is not ``passive``."""

    def add_forces(self, c: granflow.ContactBatch) -> None:
        c.fn -= 1000.0 * c.touch


class AttractionPlugin:
    @granflow.hookimpl
    def granflow_force_laws(self) -> dict[str, type]:
        return {"attraction": Attraction}


@pytest.mark.filterwarnings("ignore:the pre-flight cannot see")
def test_a_law_that_is_not_passive_turns_the_energy_check_off() -> None:
    """Two discs meeting head-on and held by an attraction of 1000 (their kinetic energy
    grows by its work, beyond anything the budget knows of): the pre-flight warns that the
    energy check cannot see the law, and the run is not stopped for runaway energy."""
    manager = granflow.PluginManager()
    manager.register(AttractionPlugin())
    sc = granflow.load_scene("two_discs", ["forces.attraction={}", "scene.steps=4000"])
    with pytest.warns(RuntimeWarning, match="energy check cannot see Attraction"):
        sim = granflow.Simulation(sc, manager)
        sim.start()
    sim.run()
    assert_finite_summary(sim.finish())


# -- overlapping starts ------------------------------------------------------------------------
def placed_pair(overlap: float, **particles: Any) -> granflow.Scene:
    """Two d0 discs at rest, no gravity, Hertz only, placed overlapping by ``overlap`` d0."""
    x = 0.5 * (1.0 - overlap)
    return scene(
        scene={"dt": 1e-6, "gravity": 0.0},
        particles={"positions": [[-x, 0.0], [x, 0.0]]} | particles,
        forces={"hertz": {"Y": 1e6}},
    )


def overlap_share(reason: str) -> float:
    """The overlap a start refusal gives, as a share of a diameter."""
    found = re.search(r"overlap by ([0-9.e+-]+) of", reason)
    assert found, reason
    return float(found.group(1))


@pytest.mark.parametrize("overlap", [0.02, 0.1, 0.5, 1.0])
def test_particles_placed_overlapping_are_refused(overlap: float) -> None:
    """Explicit particles overlapping at the start are bad input whatever dt is: a SceneError
    naming ``particles.positions``, the pair and how much they overlap as a share of their
    mean diameter (at 1.0 they are at the same place)."""
    kind, result, _ = outcome(placed_pair(overlap), 10)
    assert kind == "scene", result
    assert result.field == "particles.positions"
    assert "particles 0 and 1" in result.reason
    assert overlap_share(result.reason) == pytest.approx(overlap, rel=1e-3)


def test_a_diameter_list_that_makes_particles_overlap_is_refused() -> None:
    """Centres 1 d0 apart are fine for d0 discs, not with diameters 1.2 and 1.0: they overlap
    by 0.1 d0, 1/11 of their mean diameter."""
    sc = placed_pair(0.0, diameters=[1.2, 1.0])
    kind, result, _ = outcome(sc, 10)
    assert kind == "scene" and result.field == "particles.positions", result
    assert "particles 0 and 1" in result.reason
    assert overlap_share(result.reason) == pytest.approx(0.1 / 1.1, rel=1e-3)


def test_a_rounding_overlap_is_not_an_overlap() -> None:
    """Discs that touch up to rounding (an overlap of 1e-12 d0) start as given."""
    kind, result, _ = outcome(placed_pair(1e-12), 10)
    assert kind == "ok", result


@pytest.mark.parametrize("overlap", [0.02, 0.1])
def test_a_start_overlap_allowed_on_purpose_flies_apart(overlap: float) -> None:
    """``particles.start_overlap`` allows a start compressed on purpose (a settled pile's
    positions): the pair then flies apart without gaining energy (kinetic energy after <=
    the Hertz energy 2/5 Y xi^(5/2) before, +1 %)."""
    kind, result, sim = outcome(placed_pair(overlap, start_overlap=0.15), 3000)
    assert kind == "ok", result
    stored = 0.4 * 1e6 * overlap**2.5
    kinetic = 0.5 * float(np.sum(sim.state.mass * np.abs(sim.state.vel) ** 2))
    assert 0 < kinetic <= 1.01 * stored


def test_a_start_overlap_past_the_overlap_check_is_refused() -> None:
    """A start overlap at or past ``stability.max_overlap`` would stop every run at step 0:
    the key itself is refused."""
    with pytest.raises(granflow.SceneError) as info:
        granflow.Simulation(placed_pair(0.02, start_overlap=0.3))
    assert info.value.field == "particles.start_overlap"
    assert "stability.max_overlap" in info.value.reason


def on_a_wall(model: str, overlap: float, **particles: Any) -> granflow.Scene:
    """A d0 disc overlapping by ``overlap`` d0 the floor line wall y = 0 (``line_wall``) or,
    straight above it, a 0.4 d0 wall disc of a floor of them (``particle_wall``)."""
    walls = {"model": model, "segments": [{"a": [-5.0, 0.0], "b": [5.0, 0.0]}]}
    if model == "particle_wall":
        walls["diameters"] = [0.4]
        probe = granflow.Simulation(scene(walls=walls, particles={"positions": [[0.0, 9.0]]}))
        disc = complex(probe.state.pos_all[probe.state.n_walls // 2])
        where = disc + 1j * (0.7 - overlap)
    else:
        where = 1j * (0.5 - overlap)
    return scene(
        walls=walls,
        particles={"positions": [[where.real, where.imag]]} | particles,
        forces=PAPER,
    )


@pytest.mark.parametrize("model", ["line_wall", "particle_wall"])
def test_a_particle_pressed_into_a_wall_at_the_start_is_warned_of(model: str) -> None:
    """A start overlap with a wall (a segment or a wall disc) pushes the particle off the
    wall, which no dt changes; below ``stability.max_overlap`` it is warned of, naming the
    particle, the wall and the overlap, and the run goes on."""
    kind = "wall segment 0" if model == "line_wall" else "wall disc"
    with pytest.warns(RuntimeWarning, match=rf"particles.positions.*particle 0.*{kind}"):
        sim = granflow.Simulation(on_a_wall(model, 0.05))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.run(200)
        assert_finite_summary(sim.finish())


@pytest.mark.parametrize("model", ["line_wall", "particle_wall"])
def test_a_particle_deep_in_a_wall_at_the_start_is_refused(model: str) -> None:
    """Past ``stability.max_overlap`` (0.25 d0) every run would stop at step 0 whatever dt
    is: a SceneError naming ``particles.positions``, the particle and the limit."""
    with pytest.raises(granflow.SceneError) as info:
        granflow.Simulation(on_a_wall(model, 0.3))
    assert info.value.field == "particles.positions"
    assert "particle 0" in info.value.reason and "stability.max_overlap" in info.value.reason


def test_a_wall_overlap_within_the_allowed_start_overlap_is_quiet() -> None:
    """A disc resting on a floor at its static overlap, allowed by ``particles.start_overlap``,
    starts without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        granflow.Simulation(on_a_wall("line_wall", 0.002, start_overlap=0.01)).run(10)


def test_overlapping_start_exits_2_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """From the command line an overlapping start is one line naming the field and the pair,
    exit 2, and no output folder."""
    path = tmp_path / "pair.toml"
    path.write_text(
        '[scene]\nname = "pair"\ndt = 1e-4\nsteps = 10\ngravity = 0.0\n'
        "[particles]\npositions = [[-0.25, 0.0], [0.25, 0.0]]\n"
        "[forces.hertz]\nY = 1e6\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--no-record"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "particles.positions" in err[0] and "particles 0 and 1" in err[0]
    assert "0.5 of" in err[0]
    assert not out.exists()


def test_single_precision_keeps_the_stability_limits() -> None:
    """``[numerics] dtype = "float32"`` moves no limit of velocity Verlet beyond the 1 %
    bisection: omega dt (undamped) and gamma dt with one and with two contacts."""
    for double, single in (
        (measured_limit("velocity_verlet"), measured_limit("velocity_verlet", dtype="float32")),
        (damping_limit("velocity_verlet", 1), damping_limit("velocity_verlet", 1, "float32")),
        (damping_limit("velocity_verlet", 2), damping_limit("velocity_verlet", 2, "float32")),
    ):
        assert single == pytest.approx(double, rel=0.02), (double, single)
