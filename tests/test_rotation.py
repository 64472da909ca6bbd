"""Rotation ([rotation]) against closed forms and conservation laws, and off by default.

Units are the paper's (d0 = 1, the mass of a d0 particle = 1, time in s, g = 10). As in
LAMMPS's pair granular (``granflow.rotation``), a torque's lever arm is l = r - xi/2 and the
slip takes the spin at r; where a closed form is sensitive to the difference at the
tolerance asked, it is written with both, the static Hertz overlap giving xi.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import granflow
from granflow.cli import main
from granflow.errors import SceneError
from granflow.state import SPIN_ARRAYS

Y = 1e6
G = 10.0
R = 0.5  # every disc here has d = 1
INERTIA = {"disc": 0.5, "sphere": 0.4}  # I / (m r^2)
INTEGRATORS = ("velocity_verlet", "semi_implicit_euler", "gear5")


def simulation(data: dict[str, Any]) -> granflow.Simulation:
    """A simulation of ``data`` without observers; starting overlaps set on purpose warn."""
    data = {"observers": {}, **data}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return granflow.Simulation(granflow.Scene(data))


# -- turning it on -------------------------------------------------------------------------
def test_the_inertia_defaults_to_the_mass_law_and_an_override_alone_makes_the_table() -> None:
    for law in ("disc", "sphere"):
        scene = granflow.load_scene("two_discs", [f'particles.mass_law="{law}"'])
        assert "rotation" not in scene.data
        assert scene.with_overrides(rotation={}).table("rotation")["inertia"] == law
    scene = granflow.load_scene("two_discs", ['rotation.inertia="disc"'])
    assert scene.table("particles")["mass_law"] == "sphere"  # the key wins over the default
    assert dict(scene.table("rotation")) == {"inertia": "disc"}


@pytest.mark.parametrize(
    ("override", "field"),
    [('rotation.inertia="cube"', "rotation.inertia"), ("rotation.spin=1", "rotation.spin")],
)
def test_bad_rotation_keys_are_one_line_naming_the_field(
    tmp_path: Any, capsys: pytest.CaptureFixture[str], override: str, field: str
) -> None:
    with pytest.raises(SceneError, match=field):
        granflow.load_scene("two_discs", [override])
    assert main(["run", "two_discs", "--set", override, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0] and "Traceback" not in err[0]


def test_rotation_off_allocates_nothing_angular() -> None:
    sim = simulation(granflow.load_scene("two_discs").to_dict())
    sim.run(10)
    state = sim.state
    assert not state.spinning and not any(hasattr(state, name) for name in SPIN_ARRAYS)
    assert all(g.spin_incidence is None for g in sim.engine.contact_groups)
    assert not any("omega" in key or "inertia" in key for key in state.to_arrays())


def test_rotation_off_gives_the_pinned_bits() -> None:
    pinned = pytest.importorskip("test_hash_pinned")
    platform = granflow.bits.platform_key()
    if platform not in pinned.PINNED:
        pytest.skip(f"no pins for {platform}")
    assert pinned.state_sha256("two_discs") == pinned.PINNED[platform]["two_discs"]


def test_an_integrator_without_rotation_is_refused_in_one_line() -> None:
    """A plugin integrator without the spin methods runs a scene without rotation and is
    refused, naming it, for one with; the built-ins all integrate rotation."""

    class Plain(granflow.Integrator):
        def before_forces(self, state: Any, dt: float) -> None:
            pass

        def after_forces(self, state: Any, dt: float) -> None:
            pass

    class Provider:
        @granflow.hookimpl
        def granflow_integrators(self) -> dict[str, type]:
            return {"plain": Plain}

    plugins = granflow.PluginManager()
    plugins.register(Provider(), name="plain-integrator")
    scene = granflow.load_scene("two_discs", ['integrator.name="plain"'])
    granflow.Simulation(scene, plugins=plugins).run(10)
    with pytest.raises(SceneError, match=r"integrator.name = 'plain': does not integrate rot"):
        granflow.Simulation(scene.with_overrides(rotation={}), plugins=plugins)
    for name in INTEGRATORS:
        scene = granflow.load_scene("two_discs", [f'integrator.name="{name}"', "rotation={}"])
        assert granflow.Simulation(scene).engine.integrator.integrates_rotation


# -- a disc on an incline ------------------------------------------------------------------
def incline(theta_deg: float, mu: float, integrator: str, inertia: str) -> dict[str, Any]:
    """The scene of a disc resting on a frictional line wall inclined at ``theta_deg``,
    overlapping it by its static Hertz overlap."""
    th = math.radians(theta_deg)
    down = complex(math.cos(th), -math.sin(th))
    xi = (G * math.cos(th) / Y) ** (2 / 3)
    p = 1j * down * (R - xi)
    return {
        "scene": {"name": "incline", "dt": 1e-4, "steps": 1},
        "walls": {
            "model": "line_wall",
            "segments": [
                {"a": [-100 * down.real, -100 * down.imag], "b": [100 * down.real, 100 * down.imag]}
            ],
        },
        "particles": {"positions": [[p.real, p.imag]], "mass_law": "disc", "start_overlap": 1e-3},
        "forces": {
            "hertz": {"Y": Y},
            "normal_dashpot": {"gamma": 200.0},
            "viscous_shear": {"gamma_s": 100.0},  # damps the Cundall spring's oscillation
            "cundall": {"k_s": 1e4, "mu": mu},
        },
        "integrator": {"name": integrator},
        "rotation": {"inertia": inertia},
    }


def roll(
    theta_deg: float, mu: float, integrator: str = "velocity_verlet", inertia: str = "disc"
) -> tuple[float, float, np.ndarray]:
    """(a, alpha, slip): the disc's acceleration down the slope and angular acceleration,
    fitted over 0.1 s to 0.5 s (past the start's settling), and its slip velocities there."""
    th = math.radians(theta_deg)
    down = complex(math.cos(th), -math.sin(th))
    sim = simulation(incline(theta_deg, mu, integrator, inertia))
    t, v, w = [], [], []
    for _ in range(100):
        sim.run(50)
        t.append(sim.time)
        v.append((sim.state.vel[0] * down.conjugate()).real)
        w.append(float(sim.state.omega[0]))
    late = np.asarray(t) > 0.1
    t_, v_, w_ = np.asarray(t)[late], np.asarray(v)[late], np.asarray(w)[late]
    return float(np.polyfit(t_, v_, 1)[0]), float(np.polyfit(t_, w_, 1)[0]), v_ + w_ * R


def arm(theta_deg: float) -> float:
    """The torque's lever arm r - xi/2 at the static overlap on the incline."""
    return R - 0.5 * (G * math.cos(math.radians(theta_deg)) / Y) ** (2 / 3)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("inertia", ["disc", "sphere"])
def test_a_disc_rolls_down_an_incline_at_g_sin_theta_over_1_plus_i_over_m_r2(
    integrator: str, inertia: str
) -> None:
    """a = g sin(theta) / (1 + I / (m r l)) while it rolls, the contact point at rest
    (r omega = -v) and the friction turning it with the arm l (shorter than r by
    xi/2 = 2e-4 r, which moves a by 1.5e-4: the tolerance, 5e-5, sees it). The fit's own
    error is below 1e-5: the Cundall spring's oscillation is damped by the viscous shear."""
    theta = 20.0
    a, _, slip = roll(theta, 0.5, integrator, inertia)
    factor = INERTIA[inertia] * R / arm(theta)  # I / (m r l)
    assert a == pytest.approx(G * math.sin(math.radians(theta)) / (1 + factor), rel=5e-5)
    assert np.max(np.abs(slip)) < 2e-3  # rolling: the contact point stays (the spring's give)


def test_it_slips_when_tan_theta_passes_mu_times_1_plus_m_r2_over_i() -> None:
    """The rolling limit for a disc (I = m r^2 / 2) is tan(theta) = 3 mu. At 0.9 of it the
    disc rolls at the rolling acceleration; at 1.1 it slides at g (sin - mu cos) and spins up
    at mu m g cos l / I, its slip growing (tolerances as for rolling, 5e-5 and 1e-4)."""
    mu = 0.2
    below = math.degrees(math.atan(0.9 * 3 * mu))
    a, _, slip = roll(below, mu)
    factor = 0.5 * R / arm(below)
    assert a == pytest.approx(G * math.sin(math.radians(below)) / (1 + factor), rel=5e-5)
    assert np.max(np.abs(slip)) < 2e-3
    above = math.degrees(math.atan(1.1 * 3 * mu))
    th = math.radians(above)
    a, alpha, slip = roll(above, mu)
    assert a == pytest.approx(G * (math.sin(th) - mu * math.cos(th)), rel=5e-5)
    inertia = 0.5 * R**2
    assert alpha == pytest.approx(-mu * G * math.cos(th) * arm(above) / inertia, rel=1e-4)
    assert slip[-1] > 0.2 and np.all(np.diff(slip) > 0)


# -- oblique impacts on walls --------------------------------------------------------------
WALLS = {  # a flat wall at y = 0 and where on it the disc lands
    "line_wall": ({"model": "line_wall", "segments": [{"a": [-50, 0], "b": [50, 0]}]}, 0.0),
    "particle_wall": (  # wall discs of 40 d0: the normal turns by 1e-3 during a contact
        {
            "model": "particle_wall",
            "diameters": [40.0],
            "segments": [{"a": [-100, 0], "b": [100, 0], "side": [0, 1]}],
        },
        20.0,  # the top of a wall disc
    ),
}


def impact(wall: str, inertia: str, u: float, forces: dict[str, Any]) -> tuple[complex, float]:
    """A disc without spin hitting the wall at vertical speed 1 and horizontal speed ``u``:
    its velocity and spin after it has left (Hertz alone normally: e = 1)."""
    walls, top = WALLS[wall]
    gap, contact = 0.005, 3.2181 * (1.0 / Y) ** 0.4  # Hertz's head-on contact time at v = 1
    x = top - u * (gap + 0.5 * contact)  # mid-contact over the top: the normal's turn cancels
    sim = simulation(
        {
            "scene": {"name": "impact", "dt": 1e-5, "steps": 1, "gravity": 0.0},
            "walls": walls,
            "particles": {"positions": [[x, R + gap]], "velocities": [[u, -1.0]]},
            "forces": {"hertz": {"Y": Y}, **forces},
            "rotation": {"inertia": inertia},
        }
    )
    sim.run(3000)  # 5 ms to the wall, a contact of 13 ms, then free flight
    assert sim.engine.current_overlap() == 0.0
    return complex(sim.state.vel[0]), float(sim.state.omega[0])


@pytest.mark.parametrize("wall", WALLS)
@pytest.mark.parametrize("inertia", ["disc", "sphere"])
def test_an_oblique_impact_that_sticks_leaves_rolling(wall: str, inertia: str) -> None:
    """An uncapped viscous shear (gamma_s = 2000/s: the slip e-folds in 2e-4 s of a 13 ms
    contact) stops the contact point: the rigid-body result is u' = u k / (1 + k) with
    k = m r^2 / I, and omega' r = -u'. The normal rebound is elastic. Tolerance 2e-3: the
    lever arm shortens by up to xi/2 = 0.4 % of r at the peak of the contact."""
    u = 0.2
    v, omega = impact(wall, inertia, u, {"viscous_shear": {"gamma_s": 2000.0}})
    k = 1.0 / INERTIA[inertia]
    assert v.real == pytest.approx(u * k / (1 + k), rel=2e-3)
    assert omega * R == pytest.approx(-v.real, rel=2e-3)
    assert v.imag == pytest.approx(1.0, rel=2e-3)


@pytest.mark.parametrize("wall", WALLS)
@pytest.mark.parametrize("inertia", ["disc", "sphere"])
def test_an_oblique_impact_that_slides_loses_2_mu_v_n(wall: str, inertia: str) -> None:
    """A stiff Cundall spring at its Coulomb cap throughout (the slip, 2, falls by
    2 mu (1 + k) v_n < 0.8): the tangential impulse is mu times the normal one, 2 m v_n,
    so u' = u - 2 mu v_n and omega' = -2 mu v_n m l / I. Tolerances: 1e-3 for u' (the
    cap's discretisation, a step in 1300), 5e-3 for omega' (the arm is up to 0.4 % short)."""
    mu, u = 0.1, 2.0
    v, omega = impact(wall, inertia, u, {"cundall": {"k_s": 1e6, "mu": mu}})
    assert v.real == pytest.approx(u - 2 * mu, rel=1e-3)
    assert omega == pytest.approx(-2 * mu * R / (INERTIA[inertia] * R**2), rel=5e-3)
    assert v.imag == pytest.approx(1.0, rel=2e-3)


# -- conservation ---------------------------------------------------------------------------
def angular_momentum(state: Any) -> tuple[float, float]:
    """(total angular momentum about the origin, orbital plus spin; the sum of the
    magnitudes of its terms, which rounding is relative to)."""
    orbital = state.mass * (state.pos.conjugate() * state.vel).imag
    spin = state.omega / state.inv_inertia
    return float(orbital.sum() + spin.sum()), float(np.abs(orbital).sum() + np.abs(spin).sum())


def cluster(
    integrator: str = "velocity_verlet", rolling: bool = False, **numerics: Any
) -> granflow.Simulation:
    """16 discs of three sizes, spinning and thrown together with friction (viscous and
    Cundall), damping (and rolling resistance), no gravity and no walls: they collide many
    times in 4000 steps."""
    resistance = {"rolling_resistance": {"mu_r": 0.1, "gamma_r": 50.0}} if rolling else {}
    rng = np.random.default_rng(7)
    k = np.arange(16)
    pos = np.column_stack((1.6 * (k % 4), 1.6 * (k // 4))) + rng.uniform(-0.1, 0.1, (16, 2))
    vel = -5.0 * (pos - pos.mean(axis=0)) + rng.normal(0, 1.0, (16, 2))
    sim = simulation(
        {
            "scene": {"name": "cluster", "dt": 2e-5, "steps": 1, "gravity": 0.0},
            "particles": {
                "positions": pos.tolist(),
                "velocities": vel.tolist(),
                "diameters": rng.choice([0.8, 1.0, 1.3], 16).tolist(),
            },
            "forces": {
                "hertz": {"Y": Y},
                "normal_dashpot": {"gamma": 100.0},
                "viscous_shear": {"gamma_s": 100.0},
                "cundall": {"k_s": 1e4, "mu": 0.5},
                **resistance,
            },
            "integrator": {"name": integrator},
            "numerics": numerics,
            "rotation": {"inertia": "disc"},
        }
    )
    sim.state.omega[:] = rng.normal(0, 5.0, 16)
    return sim


@pytest.mark.parametrize("rolling", [False, True], ids=["sliding", "rolling"])
@pytest.mark.parametrize("integrator", ["velocity_verlet", "semi_implicit_euler"])
def test_a_free_cluster_conserves_its_angular_momentum(integrator: str, rolling: bool) -> None:
    """Total angular momentum, orbital plus spin, is conserved to rounding, because the two
    lever arms r_i - xi/2 and r_j - xi/2 add up to the distance of the centres (with r
    alone it would drift by xi F_t per contact), and a rolling torque's reaction is its
    opposite. Both schemes kick with forces at one set of positions, so the step keeps it
    exactly. Tolerance 1e-12 of the terms' magnitudes."""
    sim = cluster(integrator, rolling)
    before, scale = angular_momentum(sim.state)
    touches = 0
    for _ in range(40):
        sim.run(100)
        touches += int(np.count_nonzero(sim.engine.pairs.touch))
    after, _ = angular_momentum(sim.state)
    assert touches > 40  # contacts seen at 40 samples: the discs collided, many times
    assert abs(after - before) < 1e-12 * scale


# -- the step's other paths ----------------------------------------------------------------
def test_threads_give_the_same_bits_with_rotation() -> None:
    """The slip and the torques are elementwise per contact and summed on the calling
    thread, so chunks on threads change no bit of a spinning run either."""
    hashes = []
    for threads in (1, 3):
        sim = cluster(threads=threads, thread_from=1)
        sim.run(2000)
        hashes.append(sim.state_sha256())
    assert hashes[0] == hashes[1]


def test_single_precision_spins_as_double_does() -> None:
    """float32 contact groups round the slip and the torques to 6e-8: after the first
    collisions the spins agree with double's to 1e-4 of their spread."""
    omega = []
    for dtype in ("float64", "float32"):
        sim = cluster(dtype=dtype)
        sim.run(2000)
        omega.append(sim.state.omega.copy())
    assert not np.array_equal(omega[0], omega[1])
    assert np.abs(omega[1] - omega[0]).max() < 1e-4 * np.ptp(omega[0])


# -- state and records ---------------------------------------------------------------------
def test_frames_carry_the_spin_where_the_run_rotates(tmp_path: Path) -> None:
    """An ``omega`` field after the others in both frame encodings, equal to the state's
    spins at the final frame; a run without rotation writes the frames it wrote before."""
    from granflow_builtins.record_mcap import McapRecorder

    from granflow.record.reader import read_record
    from granflow.record.schema import FRAME_STRIDE, SPIN_FRAME_STRIDE

    scene = granflow.load_scene("small_hopper", ["rotation={}"]).with_overrides(observers={})
    recorders = [McapRecorder(file="p.mcap"), McapRecorder(file="j.mcap", frame_encoding="json")]
    sim = granflow.Simulation(scene, observers=recorders, output_dir=tmp_path)
    sim.run(4000)
    sim.finish()
    s = sim.state
    order = np.argsort(s.ids[s.alive])
    for name in ("p.mcap", "j.mcap"):
        last = list(read_record(tmp_path / name).frames())[-1]
        assert last.omega is not None and np.any(last.omega != 0)
        np.testing.assert_array_equal(last.omega[np.argsort(last.ids)], s.omega[s.alive][order])
    assert SPIN_FRAME_STRIDE == FRAME_STRIDE + 8
    plain = granflow.load_scene("small_hopper").with_overrides(observers={})
    sim = granflow.Simulation(plain, observers=[McapRecorder()], output_dir=tmp_path / "off")
    sim.run(10)
    sim.finish()
    assert all(f.omega is None for f in read_record(tmp_path / "off" / "run.mcap").frames())


def test_the_statistics_keep_the_spins_energy_apart_where_the_run_rotates() -> None:
    """With rotation the statistics add ``rotational_energy``, I omega^2 / 2 of the particles
    in play, beside ``kinetic_energy``, which stays translational: together they are the
    energy check's kinetic energy. Without rotation the statistics are the five of before."""
    from granflow.energy import kinetic
    from granflow.record.memory import MemoryRecord

    scene = granflow.load_scene("small_hopper", ["rotation={}"]).with_overrides(observers={})
    record = MemoryRecord(every=1000)
    sim = granflow.Simulation(scene, observers=[record])
    sim.run(4000)
    last = list(record.statistics())[-1]
    s = sim.state
    assert last.step == sim.step == 4000
    spin = 0.5 * np.sum(s.omega[s.alive] ** 2 / s.inv_inertia[s.alive])
    translation = 0.5 * np.sum(s.mass[s.alive] * np.abs(s.vel[s.alive]) ** 2)
    assert last.values["rotational_energy"] == pytest.approx(spin, rel=1e-12) and spin > 0
    assert last.values["kinetic_energy"] == pytest.approx(translation, rel=1e-12)
    assert spin + translation == pytest.approx(kinetic(s), rel=1e-12)
    plain = granflow.load_scene("small_hopper").with_overrides(observers={})
    record = MemoryRecord(every=1000)
    granflow.Simulation(plain, observers=[record]).run(1000)
    assert {tuple(x.values) for x in record.statistics()} == {
        ("particles", "discharged", "kinetic_energy", "max_overlap_ratio", "contacts")
    }


def test_the_rerun_view_colours_by_spin() -> None:
    """Clockwise dark, counter-clockwise bright, at rest between; a frame of a run without
    rotation is at rest throughout."""
    from granflow.record.colors import color_range, legend_labels, particle_colors
    from granflow.record.model import Frame

    ids, pos = np.arange(3), np.array([0j, 1 + 0j, 2 + 0j])
    spinning = Frame(0, 0.0, ids, pos, np.zeros(3, complex), np.ones(3), np.array([-2.0, 0, 2]))
    low, high = color_range(spinning, "spin")
    assert (low, high) == (-2.0, 2.0)  # the 95th percentile of |omega|
    brightness = particle_colors(spinning, "spin").astype(int).sum(axis=1)
    assert brightness[0] < brightness[1] < brightness[2]
    still = Frame(0, 0.0, ids, pos, np.zeros(3, complex), np.ones(3))
    assert len({tuple(c) for c in particle_colors(still, "spin")}) == 1
    assert "rad/s" in legend_labels(low, high, "spin", "paper")[0]


# -- rolling resistance --------------------------------------------------------------------
def rolling_on_a_floor(v0: float, mu_r: float, inertia: str) -> granflow.Simulation:
    """A disc rolling at ``v0`` (its spin matched) on a flat frictional line wall, resting
    at its static Hertz overlap, with a constant rolling torque ``mu_r`` R |F_n|."""
    xi = (G / Y) ** (2 / 3)
    sim = simulation(
        {
            "scene": {"name": "floor", "dt": 1e-4, "steps": 1},
            "walls": {"model": "line_wall", "segments": [{"a": [-50, 0], "b": [50, 0]}]},
            "particles": {
                "positions": [[0.0, R - xi]],
                "velocities": [[v0, 0.0]],
                "start_overlap": 1e-3,
            },
            "forces": {
                "hertz": {"Y": Y},
                "normal_dashpot": {"gamma": 200.0},
                "viscous_shear": {"gamma_s": 100.0},
                "cundall": {"k_s": 1e4, "mu": 0.5},
                "rolling_resistance": {"mu_r": mu_r},
            },
            "rotation": {"inertia": inertia},
        }
    )
    sim.state.omega[:] = -v0 / R
    return sim


@pytest.mark.parametrize("inertia", ["disc", "sphere"])
def test_a_disc_rolling_on_a_floor_stops_where_the_constant_torque_says(inertia: str) -> None:
    """Rolling without slipping (r omega = -v) against T = mu_r r m g decelerates at
    a = mu_r r g / (l + I / (m r)), l = r - xi/2 the friction's arm at the static overlap, so
    it stops after v0^2 / (2 a) (3 v0^2 / (4 mu_r g) for a disc) and stays. Tolerance 2e-4:
    the start's settling and the stop's last steps."""
    v0, mu_r = 1.0, 0.1
    sim = rolling_on_a_floor(v0, mu_r, inertia)
    a = mu_r * R * G / (arm(0.0) + INERTIA[inertia] * R)
    sim.run(int(1.5 * v0 / a / 1e-4))  # half as long again as it rolls
    assert sim.state.pos[0].real == pytest.approx(v0**2 / (2 * a), rel=2e-4)
    assert abs(sim.state.vel[0]) < 1e-4 * v0 and abs(sim.state.omega[0]) < 1e-3  # at rest


def test_rolling_resistance_needs_rotation_and_is_off_unless_listed() -> None:
    data = rolling_on_a_floor(1.0, 0.1, "disc").scene.to_dict()
    del data["rotation"]
    with pytest.raises(SceneError, match="rotation = None: RollingResistance"):
        simulation(data)
    plain = simulation(granflow.load_scene("two_discs", ["rotation={}"]).to_dict())
    assert not plain.engine.rolling and "tr" not in vars(plain.engine.pairs)
    assert plain.engine.pairs.rolling_incidence is None


def test_the_spins_follow_their_particles_through_every_change_of_slots() -> None:
    """Insertion (at rest, with I = factor m r^2), compaction, Z order, growth and a
    checkpoint's arrays keep each particle's spin with it; the walls never spin."""
    from granflow.state import ParticleState

    state = ParticleState(np.array([5 + 0j, 6 + 0j]), np.array([0.5, 0.5]), capacity=2)
    state.spin(0.4)
    state.insert(np.arange(4) + 0j, np.array([1.0, 2.0, 1.0, 2.0]), np.array([1.0, 8, 1, 8]))
    state.omega[:] = 10.0 * state.ids
    np.testing.assert_array_equal(state.inv_inertia, 1 / (0.4 * state.mass * state.diam**2 / 4))
    state.alive[1] = False
    state.compact()
    state.reorder(np.array([2, 0, 1]))
    state.insert(np.array([9 + 0j]), np.array([1.0]), np.array([1.0]))  # grows the buffers
    np.testing.assert_array_equal(state.omega, [30.0, 0.0, 20.0, 0.0])
    assert list(state.ids) == [3, 0, 2, 4] and np.all(state.omega_all[:2] == 0)
    restored = ParticleState.from_arrays(state.to_arrays())
    assert restored.inertia_factor == 0.4
    np.testing.assert_array_equal(restored.omega_all, state.omega_all)
    np.testing.assert_array_equal(restored.inv_inertia, state.inv_inertia)
