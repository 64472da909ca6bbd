"""The terminal progress line."""

from __future__ import annotations

import io

import granflow
from granflow.progress import Progress


def test_progress_line_shows_eta_particles_and_rate() -> None:
    stream = io.StringIO()
    scene = granflow.load_scene("small_hopper", ["scene.steps=400"])
    sim = granflow.Simulation(scene, observers=[Progress(400, stream=stream, interval=0.0)])
    sim.run()
    sim.finish()
    text = stream.getvalue()
    last = text.rstrip("\n").split("\r")[-1]
    assert "400/400 steps" in last
    assert "ETA" in last and "200 particles" in last and "particle-steps/s" in last
    assert text.count("\r") > 2 and text.endswith("\n")


def test_lines_fit_the_terminal() -> None:
    from granflow.progress import PlacementProgress, fit_to_terminal

    assert fit_to_terminal("x" * 200, columns=40) == "x" * 38 + "…"
    assert fit_to_terminal("short", columns=40) == "short"
    stream = io.StringIO()
    sim = granflow.Simulation(
        granflow.load_scene("small_hopper", ["particles.count=50"]),
        placing=PlacementProgress(stream),
    )
    assert sim.state.n == 50
    assert stream.getvalue().endswith("placing particles: 50 of 50\n")
