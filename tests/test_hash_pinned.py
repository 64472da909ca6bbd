"""The built-in scenes' state hashes after a fixed number of steps, pinned as the unoptimised
step loop computed them: work arrays, ``out=`` and any other speed-up of the default path
must leave every bit of every run as it was.

The bits depend on numpy's compiled loops (a complex product may round differently with
other SIMD paths), so the pins hold for the numpy and processor family they were taken
with, and the test skips elsewhere: regenerate them there from the code before the change.
"""

from __future__ import annotations

import platform

import numpy as np
import pytest

import granflow

PINNED = {  # scene, steps -> state_sha256 (numpy 2.4, x86_64)
    ("small_hopper", 5000): "959b804876a8748778c3176c984908ce73810ff87c96e6c3498580be1bcec40e",
    ("two_discs", 4000): "49045c1d08ee03ce75366c70f95c836af475eb0a79fc21d9684b0a8250d9c3f3",
    ("slope", 3000): "277b5fda1804e50fcdab16548392048234fbadd8a2bdc55dd067c490c21e9ab6",
    ("fig1", 20000): "caeb45f3154ed43d57f2dba7e17b661e2b7371093038f24a3cf06278a6504342",
    ("fig2", 4000): "fe8f09ee2e9135ae21207246021fec8bc086f555159e92aebcf022b7966bb0dc",
    ("fig3", 4000): "0347e6d59e7314558229f03c12bbafeb12e05403854043adfb54d2d3bc56ecdf",
    ("fig4", 6000): "bc6556d957c6d5ee1c595c312eb5606a538ae2d8fe1dfc24cfd9e80763dd89d4",
}

pytestmark = pytest.mark.skipif(
    not np.__version__.startswith("2.4.") or platform.machine() != "x86_64",
    reason="pinned with numpy 2.4 on x86_64",
)


@pytest.mark.parametrize(("name", "steps"), sorted(PINNED), ids=lambda v: str(v))
def test_default_runs_keep_their_bits(name: str, steps: int) -> None:
    scene = granflow.load_scene(name, [f"scene.steps={steps}"])
    scene.data["observers"] = {}  # observers never change a run; leaving them out is faster
    sim = granflow.Simulation(scene)
    sim.run()
    assert sim.state_sha256() == PINNED[(name, steps)]
