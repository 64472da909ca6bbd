"""Physics checks against closed forms and conservation laws (DESIGN.md, section 2).

Every test states its tolerance and where the tolerance comes from. Units are the paper's:
d0 = 1, the mass of a d0 particle = 1, time in s. Scenes are built from dicts by the helpers
below; each test builds only what it needs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import granflow

Y = 1e6  # the paper's Hertz constant
HERTZ_TIME = 3.2181  # head-on Hertz contact time in units of (m_eff / Y)^(2/5) v^(-1/5)

# G -> e for the dashpot gamma * m_eff * v_n (DESIGN.md, section 2):
# (allowed to turn attractive, clipped at zero).
RESTITUTION_TABLE = {
    0.01: (0.982, 0.983),
    0.05: (0.914, 0.918),
    0.1: (0.833, 0.845),
    0.2: (0.689, 0.721),
    0.5: (0.357, 0.468),
    1.0: (0.041, 0.252),
}

PAPER_FORCES: dict[str, dict[str, Any]] = {
    "hertz": {"Y": Y},
    "normal_dashpot": {"gamma": 100.0},
    "viscous_shear": {"gamma_s": 100.0},
    "cundall": {"k_s": 1000.0, "mu": 0.5},
}


# -- helpers ------------------------------------------------------------------------------
def scene(
    *,
    dt: float,
    particles: dict[str, Any],
    forces: dict[str, dict[str, Any]],
    gravity: float = 0.0,
    walls: dict[str, Any] | None = None,
    integrator: str = "velocity_verlet",
    **extra: Any,
) -> granflow.Scene:
    """A scene from plain tables; ``extra`` adds further top-level tables."""
    data: dict[str, Any] = {
        "scene": {"name": "physics", "dt": dt, "steps": 1, "gravity": gravity},
        "particles": particles,
        "forces": forces,
        "integrator": {"name": integrator},
    }
    if walls is not None:
        data["walls"] = walls
    data.update(extra)
    return granflow.Scene(data)


def masses(diameters: tuple[float, ...], mass_law: str, mass: float = 1.0) -> np.ndarray:
    """Masses by the scene's mass law, as the engine computes them (d0 = 1)."""
    exponent = 3.0 if mass_law == "sphere" else 2.0
    return mass * np.asarray(diameters) ** exponent


def reduced_mass(diameters: tuple[float, float], mass_law: str, mass: float = 1.0) -> float:
    m1, m2 = masses(diameters, mass_law, mass)
    return float(m1 * m2 / (m1 + m2))


def two_discs(
    v: float,
    diameters: tuple[float, float],
    dt: float,
    forces: dict[str, dict[str, Any]],
    gap: float,
    integrator: str = "velocity_verlet",
    mass_law: str = "sphere",
    mass: float = 1.0,
) -> granflow.Scene:
    """Two discs on the x axis, ``gap`` apart, approaching head-on at relative speed ``v``."""
    d1, d2 = diameters
    x1, x2 = -(0.5 * d1 + 0.5 * gap), 0.5 * d2 + 0.5 * gap
    particles = {
        "positions": [[x1, 0.0], [x2, 0.0]],
        "velocities": [[0.5 * v, 0.0], [-0.5 * v, 0.0]],
        "diameters": [d1, d2],
        "mass_law": mass_law,
        "mass": mass,
    }
    return scene(dt=dt, particles=particles, forces=forces, integrator=integrator)


def collide(sc: granflow.Scene, max_steps: int = 100_000) -> tuple[float, float]:
    """Run a head-on two-disc collision to its end; returns (contact time, restitution).

    Contact begins and ends where the overlap (d1 + d2)/2 - |r12|, computed from the
    positions after each step, changes sign; both crossings are interpolated linearly
    between steps. Restitution is the ratio of relative normal speeds after and before.
    """
    sim = granflow.Simulation(sc)
    sim.start()
    s = sim.state
    sum_r = 0.5 * float(s.diam[0] + s.diam[1])
    v_before = float((s.vel[0] - s.vel[1]).real)

    def overlap() -> float:
        return sum_r - abs(s.pos[1] - s.pos[0])

    previous, t_in = overlap(), None
    for _ in range(max_steps):
        sim.run(1)
        now = overlap()
        if t_in is None and now > 0:
            t_in = sim.time - sim.dt * now / (now - previous)
        elif t_in is not None and now <= 0:
            t_out = sim.time - sim.dt * now / (now - previous)
            v_after = float((s.vel[0] - s.vel[1]).real)
            return t_out - t_in, -v_after / v_before
        previous = now
    raise AssertionError("the collision did not end")


def hertz_time(m_eff: float, v: float) -> float:
    return HERTZ_TIME * (m_eff / Y) ** 0.4 * v**-0.2


def touching(sim: granflow.Simulation) -> bool:
    return any(g.size and bool(np.any(g.touch)) for g in sim.engine.contact_groups)


# -- 1. Hertz contact time ------------------------------------------------------------------
HERTZ_CASES = [
    # (relative speed, diameters, mass law, mass of a d0 particle)
    (1.0, (1.0, 1.0), "sphere", 1.0),
    (0.3, (1.0, 1.0), "sphere", 1.0),
    (3.0, (1.0, 0.6), "sphere", 1.0),
    (1.0, (1.2, 0.8), "disc", 2.0),
]


@pytest.mark.parametrize("integrator", ["velocity_verlet", "semi_implicit_euler", "gear5"])
@pytest.mark.parametrize("case", HERTZ_CASES, ids=lambda c: f"v{c[0]}-d{c[1][1]}-{c[2]}")
def test_hertz_contact_time(integrator: str, case: tuple) -> None:
    """t_c = 3.2181 (m_eff/Y)^(2/5) v^(-1/5) at 50 steps per contact, within 0.1 % for the
    second-order schemes and 1e-4 for gear5, and the collision elastic (|e - 1| < 1e-3).
    Measured: |error| <= 2.2e-4 (velocity Verlet and semi-implicit Euler, which give the
    same positions) and <= 1.7e-5 (gear5); the 4-digit constant itself is 1.1e-5 above the
    exact 3.21807. |e - 1| measured <= 1e-4."""
    v, diameters, mass_law, mass = case
    m_eff = reduced_mass(diameters, mass_law, mass)
    expected = hertz_time(m_eff, v)
    dt = expected / 50
    sc = two_discs(v, diameters, dt, {"hertz": {"Y": Y}}, 0.002, integrator, mass_law, mass)
    t_c, e = collide(sc)
    assert t_c == pytest.approx(expected, rel=1e-4 if integrator == "gear5" else 1e-3)
    assert e == pytest.approx(1.0, abs=1e-3)


# -- 2. restitution against G ----------------------------------------------------------------
@pytest.mark.parametrize("integrator", ["velocity_verlet", "gear5"])
@pytest.mark.parametrize("clip", [False, True], ids=["attractive", "clipped"])
@pytest.mark.parametrize("G", list(RESTITUTION_TABLE))
def test_restitution_depends_only_on_G(integrator: str, clip: bool, G: float) -> None:
    """e(G) matches DESIGN.md's table within 3e-3 absolute, for two different (m_eff, v)
    with the same G = gamma (m_eff/Y)^(2/5) v^(-1/5); the two agree within 1e-6.

    200 steps per elastic contact time. The dashpot force jumps to gamma m_eff v at first
    touch, so the phase of the first overlapping step matters at O(G dt / T): each run starts
    5.5 steps from contact, putting that step half a step into the contact (midpoint rule).
    Measured against a fine ODE solution: velocity Verlet |error| <= 1.8e-3 (first order
    through the half-step velocity the dashpot sees), gear5 <= 7e-4; the table itself is
    rounded to 1e-3.
    """
    attractive, clipped = RESTITUTION_TABLE[G]
    expected = clipped if clip else attractive
    values = []
    for v, diameters in ((1.0, (1.0, 1.0)), (3.0, (1.0, 0.6))):
        m_eff = reduced_mass(diameters, "sphere")
        scale = (m_eff / Y) ** 0.4 * v**-0.2
        dt = HERTZ_TIME * scale / 200
        forces = {"hertz": {"Y": Y}, "normal_dashpot": {"gamma": G / scale, "clip": clip}}
        _, e = collide(two_discs(v, diameters, dt, forces, 5.5 * v * dt, integrator))
        values.append(e)
    assert values[0] == pytest.approx(expected, abs=3e-3)
    assert values[1] == pytest.approx(values[0], abs=1e-6)


def test_clipped_restitution_does_not_depend_on_table_order() -> None:
    """The clipped column of the table holds whichever order the force tables are in
    (G = 1: e = 0.252 within 3e-3)."""
    scale = (0.5 / Y) ** 0.4
    dt = HERTZ_TIME * scale / 200
    forces = {"normal_dashpot": {"gamma": 1.0 / scale, "clip": True}, "hertz": {"Y": Y}}
    _, e = collide(two_discs(1.0, (1.0, 1.0), dt, forces, 5.5 * dt))
    assert e == pytest.approx(RESTITUTION_TABLE[1.0][1], abs=3e-3)


# -- 3. Hooke contact time --------------------------------------------------------------------
@pytest.mark.parametrize("v", [0.1, 1.0, 10.0])
@pytest.mark.parametrize("diameters", [(1.0, 1.0), (1.0, 0.5)])
def test_hooke_contact_time(v: float, diameters: tuple[float, float]) -> None:
    """t_c = pi sqrt(m_eff / k), independent of speed, within 0.1 % at 50 steps per contact
    (velocity Verlet's phase error (omega dt)^2 / 24 is 1.6e-4 there); e = 1 within 1e-3."""
    k = 1e5
    m_eff = reduced_mass(diameters, "sphere")
    expected = math.pi * math.sqrt(m_eff / k)
    dt = expected / 50
    sc = two_discs(v, diameters, dt, {"hooke": {"k": k}}, 5.5 * v * dt)
    t_c, e = collide(sc)
    assert t_c == pytest.approx(expected, rel=1e-3)
    assert e == pytest.approx(1.0, abs=1e-3)


# -- 4. energy of an elastic gas --------------------------------------------------------------
def elastic_gas(
    n: int = 80, side: float = 12.0, v_rms: float = 2.0, seed: int = 7
) -> granflow.Scene:
    """``n`` d0 discs on a jittered grid in a square box of line walls, random velocities
    with zero total momentum, Hertz contacts only, no gravity, dt = 2e-4 (the paper's)."""
    rng = np.random.default_rng(seed)
    per_row = math.ceil(math.sqrt(n))
    pitch = side / per_row
    centres = (np.arange(per_row) + 0.5) * pitch - 0.5 * side
    grid = np.array([(x, y) for x in centres for y in centres][:n])
    grid += rng.uniform(-0.1, 0.1, grid.shape) * (pitch - 1.0)
    vel = rng.normal(0.0, v_rms / math.sqrt(2.0), (n, 2))
    vel -= vel.mean(axis=0)
    h = 0.5 * side
    corners = [[-h, -h], [h, -h], [h, h], [-h, h]]
    segments = [{"a": corners[k], "b": corners[(k + 1) % 4]} for k in range(4)]
    return scene(
        dt=2e-4,
        particles={"positions": grid.tolist(), "velocities": vel.tolist()},
        forces={"hertz": {"Y": Y}},
        walls={"model": "line_wall", "segments": segments},
    )


def total_energy(sim: granflow.Simulation) -> float:
    """Kinetic energy plus the Hertz energy 2/5 Y xi^(5/2) of every touching contact."""
    s = sim.state
    energy = 0.5 * float(np.sum(s.mass * np.abs(s.vel) ** 2))
    for group in sim.engine.contact_groups:
        if group.size:
            energy += 0.4 * Y * float(np.sum(group.xi**2.5))
    return energy


def touching_pairs(sim: granflow.Simulation) -> set[tuple[int, int]]:
    """Particle-particle contacts now touching, as pairs of particle ids."""
    p, s = sim.engine.pairs, sim.state
    if p.size == 0:
        return set()
    t = np.asarray(p.touch, bool)
    w = s.n_walls
    return set(zip(s.ids[p.i[t] - w].tolist(), s.ids[p.j[t] - w].tolist(), strict=True))


def test_elastic_gas_conserves_energy() -> None:
    """80 discs, Hertz only, line-wall box, 3 s at dt = 2e-4 (about 50 steps per
    collision): |E(t) - E(0)| / E(0) < 1e-3 at every 10th step, over at least 400 pair
    collisions. Measured: 772 pair collisions, largest drift 1.6e-4 (2.8e-4 over 4 s)."""
    sim = granflow.Simulation(elastic_gas())
    sim.start()
    e0 = total_energy(sim)
    worst, collisions, before = 0.0, 0, set()
    for step in range(15_000):
        sim.run(1)
        now = touching_pairs(sim)
        collisions += len(now - before)
        before = now
        if step % 10 == 0:
            worst = max(worst, abs(total_energy(sim) - e0) / e0)
    assert collisions >= 400
    assert worst < 1e-3
    assert np.all(np.abs(sim.state.pos.real) < 6.0) and np.all(np.abs(sim.state.pos.imag) < 6.0)


# -- 5. a disc on an inclined frictional line wall ----------------------------------------------
def disc_on_slope(alpha_deg: float, mu: float) -> tuple[granflow.Scene, complex, complex]:
    """A d0 disc at rest on a line wall inclined at ``alpha``, pressed in by its static
    Hertz overlap (m g cos(alpha) / Y)^(2/3). Returns the scene, the unit vector down the
    slope and the start position."""
    a = math.radians(alpha_deg)
    down = complex(math.cos(a), -math.sin(a))
    normal = complex(math.sin(a), math.cos(a))
    g = 10.0
    xi = (g * math.cos(a) / Y) ** (2.0 / 3.0)
    start = (0.5 - xi) * normal
    end_a, end_b = -50.0 * down, 50.0 * down
    forces = {
        "hertz": {"Y": Y},
        "normal_dashpot": {"gamma": 500.0},
        "viscous_shear": {"gamma_s": 100.0},
        "cundall": {"k_s": 1000.0, "mu": mu},
    }
    sc = scene(
        dt=1e-4,
        gravity=g,
        particles={"positions": [[start.real, start.imag]], "start_overlap": 0.01},
        forces=forces,
        walls={
            "model": "line_wall",
            "segments": [{"a": [end_a.real, end_a.imag], "b": [end_b.real, end_b.imag]}],
        },
    )
    return sc, down, start


def slope_history(alpha_deg: float, mu: float, seconds: float = 1.5) -> tuple[np.ndarray, ...]:
    """Times, displacements down the slope and velocities down the slope, every 100 steps."""
    sc, down, start = disc_on_slope(alpha_deg, mu)
    sim = granflow.Simulation(sc)
    sim.start()
    times, along, speed = [], [], []
    for _ in range(round(seconds / (100 * sc.dt))):
        sim.run(100)
        times.append(sim.time)
        along.append(((sim.state.pos[0] - start) * down.conjugate()).real)
        speed.append((sim.state.vel[0] * down.conjugate()).real)
    return np.array(times), np.array(along), np.array(speed)


@pytest.mark.parametrize("alpha", [10.0, 20.0, 25.0])
def test_disc_sticks_on_slope_below_friction_angle(alpha: float) -> None:
    """tan(alpha) < mu = 0.5: after 1.5 s the disc is at rest (|v| < 1e-6) and has moved
    only the Cundall spring's static stretch m g sin(alpha) / k_s (within 5 %, and < 0.01 d0).
    Measured: that stretch to 1e-7 relative, |v| <= 3e-9."""
    _, along, speed = slope_history(alpha, mu=0.5)
    stretch = 10.0 * math.sin(math.radians(alpha)) / 1000.0
    assert abs(speed[-1]) < 1e-6
    assert abs(along[-1]) < 0.01
    assert along[-1] == pytest.approx(stretch, rel=0.05)


@pytest.mark.parametrize("alpha", [28.0, 30.0, 40.0])
def test_disc_slides_on_slope_above_friction_angle(alpha: float) -> None:
    """tan(alpha) > mu = 0.5: the velocity down the slope grows at g (sin alpha - mu cos
    alpha) within 2 % (line fit over 0.5 s to 1.5 s). Measured: within 1e-11."""
    times, _, speed = slope_history(alpha, mu=0.5)
    a = math.radians(alpha)
    expected = 10.0 * (math.sin(a) - 0.5 * math.cos(a))
    late = times > 0.5
    fitted = np.polyfit(times[late], speed[late], 1)[0]
    assert fitted == pytest.approx(expected, rel=0.02)


def test_slope_scene_runs_with_default_stability_checks() -> None:
    """The built-in ``slope`` scene (a disc that sticks) must run with default checks."""
    sim = granflow.Simulation(granflow.load_scene("slope"))
    sim.run(2000)
    assert abs(sim.state.vel[0]) < 0.1


# -- 6. a wall is a d0 disc of infinite mass ------------------------------------------------------
def pressed_disc(
    kind: str, d: float, vel: tuple[float, float], xi: float = 0.002
) -> granflow.Simulation:
    """A disc of diameter ``d`` overlapping its partner by ``xi`` below it, moving at ``vel``.

    ``kind``: "line" (a line wall y = 0), "wall_disc" (one fixed particle-wall disc of
    diameter d0) or "heavy" (a free d0 disc of mass 1e15). Both discs sit where the overlap
    is ``xi``, on the line's normal through the particle.
    """
    y = 0.5 * d - xi
    y_partner = y - (0.5 * d + 0.5 - xi)
    particles: dict[str, Any] = {"positions": [[0.0, y]], "velocities": [list(vel)]}
    particles["diameters"] = [d]
    particles["start_overlap"] = 0.01  # pressed into its partner on purpose
    walls = None
    if kind == "line":
        walls = {"model": "line_wall", "segments": [{"a": [-50.0, 0.0], "b": [50.0, 0.0]}]}
    elif kind == "wall_disc":
        # a segment shorter than one disc gives a single wall disc at its start
        segment = {"a": [0.0, y_partner], "b": [0.5, y_partner]}
        walls = {"model": "particle_wall", "diameters": [1.0], "segments": [segment]}
    else:
        particles = {
            "positions": [[0.0, y], [0.0, y_partner]],
            "velocities": [list(vel), [0.0, 0.0]],
            "diameters": [d, 1.0],
            "start_overlap": 0.01,
        }
    sim = granflow.Simulation(scene(dt=1e-4, particles=particles, forces=PAPER_FORCES, walls=walls))
    if kind == "heavy":
        sim.state.mass[1] = 1e15
        sim.state.inv_mass[1] = 1e-15
    sim.start()
    return sim


def contact_of(sim: granflow.Simulation) -> tuple[float, float, complex]:
    """(fn, ft, acceleration of particle 0) of the one touching contact."""
    found = [
        (float(g.fn[k]), float(g.ft[k]))
        for g in sim.engine.contact_groups
        if g.size
        for k in np.flatnonzero(g.touch)
    ]
    assert len(found) == 1
    return found[0][0], found[0][1], complex(sim.state.acc[0])


@pytest.mark.parametrize("d", [1.0, 0.7])
@pytest.mark.parametrize(
    ("vel", "capped"),
    [((0.5, -0.3), False), ((3.0, -0.3), True), ((-2.0, 0.1), True)],
    ids=["below-cap", "at-cap", "unloading-at-cap"],
)
def test_wall_contact_equals_infinitely_heavy_d0_disc(
    d: float, vel: tuple[float, float], capped: bool
) -> None:
    """Full paper model (Hertz, dashpot, viscous shear, Cundall) with a tangential velocity:
    at the same overlap the line wall, a fixed wall disc and a free d0 disc of mass 1e15
    give the same fn, ft and acceleration (relative 1e-9; measured ~1e-15), with ft below
    the Coulomb cap mu |fn|, at it, and at it while the contact unloads. The two disc
    partners share their geometry as the disc slides, so they stay equal over 50 steps
    (forces relative 1e-9, positions 1e-12, velocities 1e-9; measured ~1e-15)."""
    sims = {kind: pressed_disc(kind, d, vel) for kind in ("line", "wall_disc", "heavy")}
    first = {kind: contact_of(sim) for kind, sim in sims.items()}
    fn, ft, acc = first["heavy"]
    for kind in ("line", "wall_disc"):
        assert first[kind][0] == pytest.approx(fn, rel=1e-9)
        assert first[kind][1] == pytest.approx(ft, rel=1e-9)
        assert abs(first[kind][2] - acc) <= 1e-9 * abs(acc)
    assert ft * vel[0] < 0  # friction opposes the sliding
    assert (abs(ft) == pytest.approx(0.5 * abs(fn), rel=1e-12)) == capped
    wall_disc, heavy = sims["wall_disc"], sims["heavy"]
    for _ in range(50):
        wall_disc.run(1)
        heavy.run(1)
        assert abs(wall_disc.state.pos[0] - heavy.state.pos[0]) < 1e-12
        assert abs(wall_disc.state.vel[0] - heavy.state.vel[0]) < 1e-9
        assert touching(wall_disc) == touching(heavy)
        if touching(heavy):
            a, b = contact_of(wall_disc), contact_of(heavy)
            assert a[0] == pytest.approx(b[0], rel=1e-9)
            assert a[1] == pytest.approx(b[1], rel=1e-9)
            assert abs(a[2] - b[2]) <= 1e-9 * abs(b[2])


def test_normal_wall_contact_equals_heavy_disc_over_whole_contact() -> None:
    """Without tangential motion the geometry of a line wall and of a heavy d0 disc stay
    the same: the whole rebound (positions and velocities) agrees within 1e-9."""
    line = pressed_disc("line", 0.8, (0.0, -0.5))
    heavy = pressed_disc("heavy", 0.8, (0.0, -0.5))
    for _ in range(400):
        line.run(1)
        heavy.run(1)
        assert abs(line.state.pos[0] - heavy.state.pos[0]) < 1e-9
        assert abs(line.state.vel[0] - heavy.state.vel[0]) < 1e-9
    assert line.state.vel[0].imag > 0  # it did rebound


# -- 7. oblique frictional wall impacts never gain energy ---------------------------------------
def time_to_hit(pos: complex, vel: complex, centres: np.ndarray, reach: np.ndarray) -> float:
    """Earliest t > 0 at which |pos + vel t - centre| = reach for some centre (inf: never)."""
    dp = pos - centres
    a = abs(vel) ** 2
    b = 2.0 * (dp * np.conj(vel)).real
    c = np.abs(dp) ** 2 - reach**2
    disc = b * b - 4.0 * a * c
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(disc)) / (2.0 * a)
    t = t[(disc > 0) & (t > 0)]
    return float(t.min()) if len(t) else math.inf


IMPACT_MODELS: dict[str, dict[str, Any]] = {
    "paper": PAPER_FORCES,
    # elastic normal force: only Coulomb slip dissipates, so a gain would show
    "elastic_friction": {"hertz": {"Y": Y}, "cundall": {"k_s": 1000.0, "mu": 0.5}},
    # a tangential spring nearly as stiff as the Hertz contact, and a low cap
    "stiff_friction": {"hertz": {"Y": Y}, "cundall": {"k_s": 5e4, "mu": 0.3}},
}


def impact_energy_ratio(
    wall: str, theta_deg: float, speed: float, offset: float, forces: dict[str, Any]
) -> float:
    """Largest kinetic energy after / before a disc hits the wall y = 0 at ``theta`` from
    the normal, over every moment of free flight after the first contact, until the disc
    is free and will not touch the wall again (on a rough wall it may bounce more than once).
    """
    dt = 1e-4
    th = math.radians(theta_deg)
    vel = speed * complex(math.sin(th), -math.cos(th))
    walls: dict[str, Any] = {
        "model": wall,
        "segments": [{"a": [-30.0, 0.0], "b": [30.0, 0.0], "side": [0.0, 1.0]}],
    }
    if wall == "particle_wall":
        walls["diameters"] = [0.4, 0.8]  # rough, as in the paper
    particles = {"positions": [[offset, 2.0]], "velocities": [[vel.real, vel.imag]]}
    sim = granflow.Simulation(scene(dt=dt, particles=particles, forces=forces, walls=walls))
    s = sim.state

    def hit(p: complex, v: complex) -> float:
        if wall == "line_wall":
            return (p.imag - 0.5) / -v.imag if v.imag < 0 else math.inf
        w = s.n_walls
        return time_to_hit(p, v, s.pos_all[:w], 0.5 * (s.diam[0] + s.diam_all[:w]))

    def kinetic() -> float:
        return 0.5 * float(s.mass[0]) * abs(s.vel[0]) ** 2

    s.pos[0] += vel * (hit(complex(s.pos[0]), vel) - 5.5 * dt)  # 5.5 steps from contact
    sim.start()
    before = kinetic()
    began, worst = False, None
    for _ in range(4000):
        sim.run(5)
        now = touching(sim)
        began |= now
        if began and not now:
            ratio = kinetic() / before
            worst = ratio if worst is None else max(worst, ratio)
            if hit(complex(s.pos[0]), complex(s.vel[0])) == math.inf:
                break
    assert worst is not None, "the disc never left the wall"
    return worst


@settings(
    max_examples=40,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    wall=st.sampled_from(["line_wall", "particle_wall"]),
    theta=st.floats(0.0, 85.0),
    speed=st.floats(0.1, 8.0),
    offset=st.floats(0.0, 1.0),
    model=st.sampled_from(list(IMPACT_MODELS)),
)
# Near-sticking impacts on a stiff spring: a Cundall spring left unrescaled at the Coulomb
# cap gains 1 % to 3 % of the kinetic energy here (checked by patching the law), so these
# cases always run.
@example(wall="line_wall", theta=15.0, speed=0.2, offset=0.0, model="stiff_friction")
@example(wall="particle_wall", theta=5.0, speed=0.2, offset=0.0, model="stiff_friction")
def test_oblique_wall_impact_never_gains_energy(
    wall: str, theta: float, speed: float, offset: float, model: str
) -> None:
    """KE after <= KE before for oblique impacts (0 to 85 degrees from the normal) on a
    line wall and on a rough particle wall. The paper's model dissipates in every contact
    (tolerance 1e-9 relative; measured ratio <= 0.90). With an elastic Hertz normal force
    the tolerance is the integration error of one Hertz contact at ~100 steps (measured:
    gain <= 1.4e-6 head-on), so 1e-5; over 1000 random impacts of these models the largest
    ratio measured was 0.999994."""
    ratio = impact_energy_ratio(wall, theta, speed, offset, IMPACT_MODELS[model])
    assert ratio <= 1.0 + (1e-9 if model == "paper" else 1e-5)
