"""The .rrd written live and the MCAP record of one run hold the same frames and positions."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import granflow
from granflow.record.reader import read_record
from granflow.record.rerun_convert import read_rrd_points


def test_rrd_and_mcap_hold_the_same_frames(tmp_path: Path) -> None:
    scene = granflow.load_scene(
        "small_hopper",
        ["scene.steps=3000", "observers.mcap.frames_every=250", "observers.rerun.every=250"],
    )
    sim = granflow.Simulation(scene, output_dir=tmp_path)
    sim.run()
    sim.finish()
    frames = {f.step: f for f in read_record(tmp_path / "run.mcap").frames()}
    points = read_rrd_points(tmp_path / "run.rrd")
    assert sorted(frames) == sorted(points) == list(range(0, 3001, 250))
    for step, frame in frames.items():
        assert len(points[step]) == len(frame.pos) > 0
        # the .rrd keeps positions as float32: 1e-5 d0 at |x|, |y| < 30 d0
        np.testing.assert_allclose(points[step], frame.pos, rtol=0, atol=1e-5)
