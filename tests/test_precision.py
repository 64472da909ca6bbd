"""Single precision (``[numerics] dtype = "float32"``): which arrays it narrows, the physics
it keeps (against double, with stated tolerances), and that runs stay reproducible."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_physics import elastic_gas, total_energy

import granflow
from granflow.cli import main

FLOAT32 = 'numerics.dtype="float32"'
Y = 1e6


def _simulation(name: str, *overrides: str) -> granflow.Simulation:
    return granflow.Simulation(granflow.load_scene(name, list(overrides)))


def test_float32_narrows_the_contacts_and_keeps_the_state_double() -> None:
    sim = _simulation("small_hopper", FLOAT32)
    sim.run(300)
    pairs = sim.engine.pairs
    assert pairs.size
    for field in ("xi", "fn", "ft", "vn", "vt", "m_eff", "sum_r"):
        assert getattr(pairs, field).dtype == np.float32, field
    assert pairs.n.dtype == np.complex64
    assert pairs.history["delta_s"].dtype == np.float32
    assert pairs.incidence.data.dtype == np.complex64
    for column in (sim.state.pos, sim.state.vel, sim.state.acc):
        assert column.dtype == np.complex128


def test_float64_is_the_default() -> None:
    sim = _simulation("small_hopper")
    sim.run(100)
    assert sim.engine.pairs.xi.dtype == np.float64 and sim.engine.pairs.n.dtype == np.complex128


def _collision(dtype: str, steps_per_collision: float = 50.0) -> tuple[float, float]:
    """(contact time, restitution) of two d0 discs head-on at 1 d0/s, elastic Hertz, far from
    the origin (x = 300 d0) so that positions of double precision matter."""
    v, m_eff = 1.0, 0.5
    dt = 3.2181 * (m_eff / Y) ** 0.4 * v**-0.2 / steps_per_collision
    gap, x0 = 5.5 * v * dt, 300.0
    scene = granflow.Scene(
        {
            "scene": {"dt": dt, "steps": 1, "gravity": 0.0},
            "particles": {
                "positions": [[x0 - 0.5 - 0.5 * gap, 0.0], [x0 + 0.5 + 0.5 * gap, 0.0]],
                "velocities": [[0.5 * v, 0.0], [-0.5 * v, 0.0]],
            },
            "forces": {"hertz": {"Y": Y}},
            "numerics": {"dtype": dtype},
            "stability": {"preflight": "off"},
        }
    )
    sim = granflow.Simulation(scene)
    s = sim.state
    touching = 0
    for _ in range(200):
        sim.run(1)
        touching += bool(1.0 - abs(complex(s.pos[1] - s.pos[0])) > 0)
        if touching and 1.0 - abs(complex(s.pos[1] - s.pos[0])) <= 0:
            break
    return touching * dt, float((s.vel[1] - s.vel[0]).real) / v


def test_float32_collision_matches_double() -> None:
    """Contact time to one step, restitution to 1e-5: the overlap's rounding (6e-8 of d0
    against a peak of 3.3e-3 d0) is far below the time step's error."""
    t64, e64 = _collision("float64")
    t32, e32 = _collision("float32")
    assert e64 == pytest.approx(1.0, abs=1e-4)
    assert e32 == pytest.approx(e64, abs=1e-5)
    assert t32 == pytest.approx(t64, rel=1e-9)  # whole steps: the same count


def _gas(dtype: str) -> tuple[float, float]:
    """(initial, final) energy of the elastic gas of test_physics (80 Hertz discs in a
    line-wall box, dt = 2e-4) over 0.4 s, its contacts in precision ``dtype``."""
    sim = granflow.Simulation(granflow.Scene({**elastic_gas().data, "numerics": {"dtype": dtype}}))
    sim.start()
    e0 = total_energy(sim)
    sim.run(2000)
    return e0, total_energy(sim)


def test_float32_conserves_energy_as_double_does() -> None:
    """Over 0.4 s velocity Verlet's own energy error at this dt is 2.1e-5; single precision
    in the contacts moves it by less than 1e-6 (measured: 9e-8)."""
    e0, e64 = _gas("float64")
    e0_32, e32 = _gas("float32")
    assert e0_32 == pytest.approx(e0, rel=1e-6)
    assert abs(e64 - e0) / e0 < 1e-4
    assert abs(e32 - e64) / e0 < 1e-6


def test_float32_runs_are_reproducible_and_resume_bit_for_bit() -> None:
    straight = _simulation("small_hopper", FLOAT32, "sources.refill.every=50")
    straight.run(3000)
    blob = straight.checkpoint()
    straight.run(3000)
    resumed = granflow.Simulation.from_checkpoint(blob)
    resumed.run(3000)
    assert resumed.state_sha256() == straight.state_sha256()
    again = _simulation("small_hopper", FLOAT32, "sources.refill.every=50")
    again.run(6000)
    assert again.state_sha256() == straight.state_sha256()
    double = _simulation("small_hopper", "sources.refill.every=50")
    double.run(6000)
    assert double.state_sha256() != straight.state_sha256()


def test_float32_threads_give_the_bits_of_one_thread() -> None:
    one = _simulation("small_hopper", FLOAT32, "scene.steps=1500")
    one.run()
    two = _simulation(
        "small_hopper", FLOAT32, "scene.steps=1500", "numerics.threads=2", "numerics.thread_from=1"
    )
    two.run()
    assert one.state_sha256() == two.state_sha256()


def test_float32_run_writes_its_summary_and_checkpoint(tmp_path: Path) -> None:
    """The largest overlap, a float32 number, goes into JSON (summary and checkpoint)."""
    out = tmp_path / "run"
    code = main(["run", "fig1", "--steps", "6000", "--set", FLOAT32, "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert 0 < summary["max_overlap_ratio"] < 0.25
    assert (out / "run.mcap").stat().st_size > 0


class NewArrays(granflow.ForceLaw):
    """A law that puts its results in new float64 arrays (adding nothing): not allowed."""

    phase = "tangential"
    passive = True

    def add_forces(self, c: granflow.ContactBatch) -> None:
        c.fn = c.fn.astype(np.float64) + np.zeros(len(c.fn))


class AddsDouble(granflow.ForceLaw):
    """A law that adds double values into the accumulators in place (adding nothing)."""

    phase = "tangential"
    passive = True

    def add_forces(self, c: granflow.ContactBatch) -> None:
        c.fn += np.zeros(len(c.fn), np.float64)
        c.ft -= np.zeros(len(c.ft), np.float64)


class Provider:
    @granflow.hookimpl
    def granflow_force_laws(self) -> dict[str, type]:
        return {"new_arrays": NewArrays, "adds_double": AddsDouble}


def _with_law(law: str, threads: int) -> tuple[granflow.Simulation, granflow.Simulation]:
    """small_hopper in float32 with and without the user's ``law``."""
    manager = granflow.PluginManager()
    manager.register(Provider())
    overrides = [FLOAT32, "scene.steps=1500", f"numerics.threads={threads}"]
    overrides += ["numerics.thread_from=1"]
    scene = granflow.load_scene("small_hopper", overrides)
    scene = scene.with_overrides(**{f"forces.{law}": {}})
    return granflow.Simulation(scene, manager), _simulation("small_hopper", *overrides)


@pytest.mark.filterwarnings("ignore:the pre-flight cannot see")
@pytest.mark.parametrize("threads", [1, 2])
def test_a_law_that_puts_fn_and_ft_in_new_arrays_is_refused_naming_it(threads: int) -> None:
    with_law, _ = _with_law("new_arrays", threads)
    with pytest.raises(granflow.PluginError) as err:
        with_law.run()
    assert str(err.value) == (
        "force law test_precision.NewArrays: contacts.fn was replaced by another array: a force "
        "law writes into fn and ft in place (contacts.fn += f, or out=contacts.fn)"
    )


@pytest.mark.filterwarnings("ignore:the pre-flight cannot see")
@pytest.mark.parametrize("threads", [1, 2])
def test_a_law_that_writes_double_values_in_place_runs_in_float32(threads: int) -> None:
    """``contacts.fn += x64`` rounds into the float32 accumulator: the run is the one without
    the law, bit for bit, and the accumulators stay the group's float32 arrays."""
    with_law, without = _with_law("adds_double", threads)
    with_law.run()
    without.run()
    assert with_law.state_sha256() == without.state_sha256()
    assert with_law.engine.pairs.fn.dtype == with_law.engine.pairs.ft.dtype == np.float32


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_the_normal_has_the_bits_of_the_complex_division(dtype: str) -> None:
    """The normal is computed as 1/|dr| times dr, which is how numpy divides a complex by a
    real: the same bits as ``dr / |dr|`` in either precision."""
    sim = _simulation("pile_100k", f'numerics.dtype="{dtype}"', "particles.count=2000")
    sim.run(50)
    pairs, pos = sim.engine.pairs, sim.state.pos_all
    dr = (pos[pairs.j] - pos[pairs.i]).astype(pairs.complex)
    assert np.count_nonzero(pairs.touch) > 2000
    assert np.array_equal(pairs.n, dr / np.abs(dr))
