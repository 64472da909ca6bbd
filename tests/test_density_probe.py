"""The density observer counts only the particles that can be in its boxes, a batch of steps
at a time: what it gathers, publishes, checkpoints and writes is what counting every particle
at every step gives, bit for bit."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import granflow
from granflow.analysis import AxisColumn, WindowMean


class EveryParticleEveryStep(granflow.Observer):
    """The paper's density the plain way: every particle binned at every sample, each field
    added to the window as it comes."""

    def __init__(self, n_avg: int = 100, sample_every: int = 1, top: float = 20.0) -> None:
        self.grid = AxisColumn(top=top).grid()
        self.window = WindowMean(n_avg // sample_every)
        self.trigger = granflow.Periodic(sample_every)
        self.published: list[tuple[int, list[float]]] = []

    def observe(self, simulation: granflow.Simulation) -> None:
        mean = self.window.add(self.grid.counts(simulation.state.pos))
        if mean is not None:
            self.published.append((simulation.step, mean[:, 0].tolist()))


class Published(granflow.Observer):
    """Keeps what the density observer publishes."""

    def __init__(self) -> None:
        self.values: list[tuple[int, list[float]]] = []

    def on_publish(self, simulation: granflow.Simulation, topic: str, values: dict) -> None:
        if topic == "density":
            self.values.append((simulation.step, values["axis"]))


def probe_of(sim: granflow.Simulation) -> Any:
    return next(o for o in sim.observers if type(o).__name__ == "DensityProbe")


def same_window(probe: Any, plain: WindowMean) -> None:
    """The probe's window, as its checkpoint keeps it, is ``plain``, bit for bit."""
    prefix = "window."
    state = probe.checkpoint_state()
    sa = {k[len(prefix) :]: v for k, v in state.items() if k.startswith(prefix)}
    sb = plain.checkpoint_state()
    assert sa.keys() == sb.keys()
    for key in sa:
        np.testing.assert_array_equal(np.asarray(sa[key]), np.asarray(sb[key]), err_msg=key)


SCENES = {
    "draining": ["scene.steps=3000"],
    "refilled": ["scene.steps=3000", "sources.refill.every=50"],
    "gear5": ["scene.steps=1500", "integrator.name=gear5", "scene.dt=5e-5"],
    "every 3rd step, windows of 99": [
        "scene.steps=3000",
        "observers.density.sample_every=3",
        "observers.density.n_avg=99",
    ],
}


@pytest.mark.parametrize("overrides", SCENES.values(), ids=SCENES.keys())
def test_the_probe_gathers_what_counting_every_particle_gives(overrides: list[str]) -> None:
    scene = granflow.load_scene("small_hopper", ["observers.density.top=20", *overrides])
    table = scene.table("observers")["density"]
    plain = EveryParticleEveryStep(int(table.get("n_avg", 100)), int(table.get("sample_every", 1)))
    published = Published()
    sim = granflow.Simulation(scene, observers=[plain, published])
    sim.run(1234)  # mid-window: the checkpoint holds a partial window
    probe = probe_of(sim)
    same_window(probe, plain.window)
    sim.run()
    same_window(probe, plain.window)
    np.testing.assert_array_equal(probe.axis, plain.window.means[:, :, 0])
    assert published.values == plain.published
    assert probe.steps == [step for step, _ in plain.published]
    assert len(plain.published) >= 10 and np.asarray(probe.axis).max() > 0


def test_particles_near_a_region_hold_every_particle_that_enters_it() -> None:
    """Between two rebuilds, no particle outside the engine's answer enters the region."""
    scene = granflow.load_scene("small_hopper", ["scene.steps=4000", "sources.refill.every=50"])
    sim = granflow.Simulation(scene)
    lo, hi = -0.78 + 0.42j, 0.78 + 20.0j
    sim.start()
    checked = 0
    for _ in range(4000):
        key, near = sim.engine.lists_key, sim.engine.particles_near(lo, hi)
        sim.run(1)
        if sim.engine.lists_key != key:
            near = sim.engine.particles_near(lo, hi)
        p = sim.state.pos
        inside = np.flatnonzero(
            (p.real >= lo.real) & (p.real < hi.real) & (p.imag >= lo.imag) & (p.imag < hi.imag)
        )
        assert np.isin(inside, near).all()
        checked += len(inside)
    assert checked > 1000
    assert len(near) < sim.state.n // 2  # the answer is much smaller than everything


def test_a_resumed_probe_continues_the_uninterrupted_one() -> None:
    scene = granflow.load_scene("small_hopper", ["observers.density.top=20", "scene.steps=2500"])
    whole = granflow.Simulation(scene)
    whole.run()
    half = granflow.Simulation(scene)
    half.run(1250)
    resumed = granflow.Simulation.from_checkpoint(half.checkpoint())
    resumed.run(1250)
    a, b = probe_of(resumed).checkpoint_state(), probe_of(whole).checkpoint_state()
    assert a.keys() == b.keys() and a["steps"] == b["steps"]
    for key in a:
        np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)
