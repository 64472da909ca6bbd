"""The hole detector and the kinematic-wave speed on synthetic fields with known answers.

A field is 60 s of 0.02-s windows on 24 boxes 1.56 d0 apart: a mean of 2 particles per box,
noise carried down by the material (a random signal with a 0.2-s correlation, std 0.3, each
height seeing it when the material brings it there), white noise of std 0.05, and holes: dips
of 60 % in the middle, 1 d0 (one sigma) high, moving at a set lab speed for 3 s, one every
4 s. The noise is what the density of a granular flow holds at the particle scale; the holes
are what moves against it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granflow.analysis.holes import detect_holes, summarise
from granflow.analysis.kinematic import axis_flow, kinematic_speed

DT, BOX, ROWS = 0.02, 1.56, 24
HEIGHTS = BOX * (np.arange(ROWS) + 0.5)


def field(
    material: float | np.ndarray,
    hole_speed: float | None = None,
    *,
    attenuation_length: float | None = None,
    noise: float = 0.3,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """(t, axis) of the synthetic field: advected noise, and holes at ``hole_speed`` (lab
    frame, d0/s) whose depth falls as exp(-height / ``attenuation_length``) if given;
    ``noise``: the advected noise's std, particles per box."""
    rng = np.random.default_rng(seed)
    t = np.arange(3000) * DT
    v = np.broadcast_to(np.asarray(material, float), HEIGHTS.shape)
    # the time the material takes from the lowest box to each height (v < 0: it comes down)
    arrival = np.concatenate(([0.0], np.cumsum(np.diff(HEIGHTS) / (0.5 * (v[1:] + v[:-1])))))
    fine = DT / 10
    tau = np.arange(int((t[-1] + 40) / fine)) * fine - 20
    signal = np.convolve(rng.standard_normal(len(tau)), np.ones(100) / 10.0, "same")
    rho = 2.0 + noise * np.interp(t[:, None] - arrival[None, :], tau, signal)
    rho += 0.05 * rng.standard_normal(rho.shape)
    if hole_speed is None:
        return t, rho
    life = 3.0
    start_height = 3.0 if hole_speed > 0 else 3.0 - hole_speed * life
    dip = np.zeros_like(rho)
    for t0 in np.arange(1.0, t[-1] - life - 1.0, 4.0) + rng.uniform(0, 0.5):
        centre = start_height + hole_speed * (t[:, None] - t0)
        alive = (t[:, None] >= t0) & (t[:, None] <= t0 + life)
        depth = 0.6 * np.ones_like(HEIGHTS)
        if attenuation_length is not None:
            depth = 0.6 * np.exp(-(HEIGHTS - HEIGHTS[1]) / attenuation_length)
        dip = np.maximum(dip, alive * depth * np.exp(-0.5 * (HEIGHTS - centre) ** 2))
    return t, rho * (1 - dip)


def test_advected_noise_moves_with_the_material() -> None:
    """No hole, and noise strong enough (std 0.5 of 2) to make regions: what the detector
    finds is noise carried down at -6.4 d0/s, so its relative speed is within 0.1 d0/s of
    zero and none of it moves up in the lab. At the usual noise (0.3) it finds at most a
    couple of regions."""
    t, rho = field(-6.4, noise=0.5)
    s = summarise(detect_holes(t, HEIGHTS, rho, np.full(ROWS, -6.4)))
    assert s.count >= 5
    assert s.lab_speed_median == pytest.approx(-6.4, abs=0.1)
    assert s.relative_speed_median == pytest.approx(0.0, abs=0.1)
    assert s.up_lab_share == 0.0
    t, rho = field(-6.4)
    assert summarise(detect_holes(t, HEIGHTS, rho, np.full(ROWS, -6.4))).count <= 3


def test_advected_noise_against_a_speed_that_changes_with_height() -> None:
    """The material slows from -9 to -4 d0/s up the column: measured against the local
    speed, the advected noise moves with it, within 0.2 d0/s (3 % of the speed: a straight
    line through a track that curves as the material speeds up), none up in the lab."""
    material = np.linspace(-9.0, -4.0, ROWS)
    t, rho = field(material, noise=0.5, seed=3)
    s = summarise(detect_holes(t, HEIGHTS, rho, material))
    assert s.count >= 5
    assert s.relative_speed_median == pytest.approx(0.0, abs=0.2)
    assert s.up_lab_share == 0.0


def test_holes_moving_up_in_the_material_while_the_material_carries_them_down() -> None:
    """Material at -6.4 d0/s, holes at +3 relative to it: -3.4 in the lab. The medians
    come within 0.5 d0/s (15 %; noise joined to a hole pulls it towards the material's
    speed) and at least 80 % of the holes move up against the material, none in the lab."""
    t, rho = field(-6.4, hole_speed=-3.4)
    holes = detect_holes(t, HEIGHTS, rho, np.full(ROWS, -6.4))
    s = summarise(holes)
    assert s.count >= 10  # 14 holes were made; advected noise may add a few
    # each made hole runs from 13.2 d0 down to 3 d0: its line lies there, within a box
    made = np.abs(holes.lab_speed + 3.4) < 1.0
    assert made.sum() >= 10
    np.testing.assert_allclose(holes.height[made], 8.1, atol=BOX)
    assert np.all(holes.bottom[made] >= 3.0 - BOX) and np.all(holes.top[made] <= 13.2 + BOX)
    assert s.lab_speed_median == pytest.approx(-3.4, abs=0.5)
    assert s.relative_speed_median == pytest.approx(3.0, abs=0.5)
    assert s.up_relative_share >= 0.8
    assert s.up_lab_share == 0.0
    assert s.lifetime_median == pytest.approx(3.0, abs=0.5)  # each hole lives 3 s
    assert math.isfinite(s.lab_speed_median_sem) and s.lab_speed_median_sem < 0.5


def test_holes_moving_up_in_the_lab() -> None:
    """Holes at +4 d0/s in the lab against material at -6.4: the lab median within
    0.6 d0/s (15 %), and most holes (at least 70 %) up in both frames."""
    t, rho = field(-6.4, hole_speed=4.0)
    s = summarise(detect_holes(t, HEIGHTS, rho, np.full(ROWS, -6.4)))
    assert s.lab_speed_median == pytest.approx(4.0, abs=0.6)
    assert s.relative_speed_median == pytest.approx(10.4, abs=0.6)
    assert s.up_lab_share >= 0.7
    assert s.up_relative_share >= 0.7


def test_attenuation_is_the_fall_of_the_depth_with_height() -> None:
    """Holes rising at +4 d0/s whose depth falls as exp(-h / 30 d0), from 0.6 by about
    0.015 per d0 over their first rows: at least 70 % come out shallower higher up, with a
    median slope below -0.005 per d0 (noise in the shallow rows flattens it); holes of
    constant depth show no trend (|median| < 0.004 per d0)."""
    t, rho = field(-6.4, hole_speed=4.0, attenuation_length=30.0)
    fading = summarise(detect_holes(t, HEIGHTS, rho, np.full(ROWS, -6.4)))
    t, rho = field(-6.4, hole_speed=4.0)
    steady = summarise(detect_holes(t, HEIGHTS, rho, np.full(ROWS, -6.4)))
    assert fading.attenuated_share >= 0.7
    assert fading.attenuation_median < -0.005
    assert abs(steady.attenuation_median) < 0.004


def test_no_hole_gives_nan_not_an_error() -> None:
    t = np.arange(500) * DT
    s = summarise(detect_holes(t, HEIGHTS, np.full((500, ROWS), 2.0), np.full(ROWS, -6.4)))
    assert s.count == 0 and math.isnan(s.lab_speed_median) and math.isnan(s.up_lab_share)


def test_the_kinematic_speed_of_a_parabolic_flux_density_relation() -> None:
    """Greenshields' v = v_f (1 - rho / rho_max) gives q = v_f rho (1 - rho / rho_max) and
    c = v_f (1 - 2 rho / rho_max). Counts spread symmetrically about a mean rho make the
    least-squares slope of q against them exactly c at that rho (to 1e-9): with v_f = -10
    and rho_max = 4, waves go down at rho = 1.5 and up, against the flow, at rho = 2.5."""
    spread = np.array([-0.5, -0.25, 0.0, 0.25, 0.5])[:, None]
    rho = np.array([1.5, 2.0, 2.5])[None, :] + spread
    flux = -10.0 * rho * (1 - rho / 4.0)
    c, sem = kinematic_speed(rho, flux)
    np.testing.assert_allclose(c, -10.0 * (1 - np.array([1.5, 2.0, 2.5]) / 2.0), atol=1e-9)
    assert c[0] < 0 < c[2]
    assert np.all(sem > 0)  # a parabola is no straight line: the fit leaves residuals


def test_the_kinematic_speed_of_pure_advection_is_the_material_speed() -> None:
    """A speed that does not depend on the density, q = v n: c = v (to 1e-9) with no
    error; a height whose count never changes has no slope (NaN)."""
    rng = np.random.default_rng(0)
    count = rng.integers(0, 5, (200, 3)).astype(float)
    count[:, 2] = 2.0
    c, sem = kinematic_speed(count, -6.4 * count)
    np.testing.assert_allclose(c[:2], -6.4, atol=1e-9)
    np.testing.assert_allclose(sem[:2], 0.0, atol=1e-9)
    assert np.isnan(c[2]) and np.isnan(sem[2])


def _frames(pos: np.ndarray, vel: np.ndarray, n: int) -> list:
    from granflow.record.model import Frame

    return [Frame(k, 0.1 * k, np.arange(len(pos)), pos, vel, np.ones(len(pos))) for k in range(n)]


def test_the_axis_flow_is_the_mean_vertical_velocity_per_box() -> None:
    """Particles in the column's boxes give their box's mean vy and its standard error;
    those outside the column (x beyond half a box) or below it count nowhere."""
    from granflow.analysis.density import BoxGrid

    grid = BoxGrid.axis(0.0, 3 * BOX)
    pos = np.array([0.1 + 0.2j, -0.3 + 0.5j, 0.2 + 2.0j, 1.0 + 0.3j, 0.0 - 1.0j])
    vel = np.array([-4.0j, -6.0j, -1.0j, -50.0j, -50.0j])
    got = axis_flow(_frames(pos, vel, 2), grid)
    np.testing.assert_allclose(got.speed[:2], [-5.0, -1.0])
    assert np.isnan(got.speed[2]) and got.samples.tolist() == [4, 2, 0] and got.frames == 2
    assert got.speed_sem[0] == pytest.approx(np.std([-4, -6, -4, -6], ddof=1) / 2)
    assert np.isnan(got.speed_sem[2]) and np.isnan(got.kinematic).all()  # counts never vary


def test_the_axis_flow_finds_denser_boxes_slower() -> None:
    """Frames where the lowest box holds 1, 2 or 3 particles moving at -8, -6 and -4 d0/s
    (q = -8, -12, -12): the material's speed is the flux over the count, -32 / 6, and the
    kinematic speed the slope of q against n, -2 d0/s (slower than the material)."""
    from granflow.analysis.density import BoxGrid

    grid = BoxGrid.axis(0.0, BOX)
    frames = []
    for n, v in ((1, -8.0), (2, -6.0), (3, -4.0)):
        pos = 0.1 + 1j * np.linspace(0.2, 1.2, n)
        frames += _frames(pos, np.full(n, 1j * v), 1)
    got = axis_flow(frames, grid)
    assert got.speed[0] == pytest.approx(-32.0 / 6.0)
    assert got.kinematic[0] == pytest.approx(-2.0)


def test_no_hole_where_the_bulk_has_not_arrived() -> None:
    """For its first 20 s the upper half of the column holds only particles falling at
    28 d0/s, a tenth of the bulk's density and fluctuating by 60 % of it (the initial
    fall): those windows make no hole (without the rule they make 14 at -28 d0/s), and the
    bulk gives its usual few noise regions at most."""
    t, rho = field(-6.4)
    _, falling = field(-28.0, noise=1.2, seed=7)
    early = t < 20.0
    rho[early, ROWS // 2 :] = np.clip(0.15 * falling[early, ROWS // 2 :], 0.0, None)
    s = summarise(detect_holes(t, HEIGHTS, rho, np.full(ROWS, -6.4)))
    assert s.count <= 3
    assert s.lab_speed_median == pytest.approx(-6.4, abs=0.2)


def test_the_package_names_the_detector_and_the_flow() -> None:
    import granflow.analysis as analysis
    from granflow.analysis import holes, kinematic

    assert analysis.detect_holes is holes.detect_holes
    assert analysis.axis_flow is kinematic.axis_flow
    assert {"detect_holes", "summarise", "axis_flow", "kinematic_speed"} <= set(analysis.__all__)
