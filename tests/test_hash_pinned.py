"""The built-in scenes' state hashes after a fixed number of steps, pinned per platform:
work arrays, ``out=`` and any other speed-up of the default path must leave every bit of
every run as it was.

The bits are a property of the platform (``granflow.bits``: numpy's version, the machine and
the SIMD paths numpy dispatches to), so each set of pins names the platform that made it,
and the test skips, saying why, on any other. ``.ci/run`` runs this file again with numpy's
wider SIMD paths switched off (``NPY_DISABLE_CPU_FEATURES``), a second platform on the same
machine. To pin a new platform, run ``python tests/test_hash_pinned.py`` there on code that
passes the pins of a platform already pinned, and add what it prints.
"""

from __future__ import annotations

import pytest

import granflow
from granflow.bits import platform_key

STEPS = {
    "small_hopper": 5000,
    "two_discs": 4000,
    "slope": 3000,
    "fig1": 20000,
    "fig2": 4000,
    "fig3": 4000,
    "fig4": 6000,
}

PINNED = {  # platform -> scene -> state_sha256 after STEPS[scene] steps
    "numpy 2.4.6, x86_64, X86_V3": {
        "fig1": "b9b45153bd97d19cc7997bf83c831479fb35e97c48b9f26a802e50af3c914c5c",
        "fig2": "fe8f09ee2e9135ae21207246021fec8bc086f555159e92aebcf022b7966bb0dc",
        "fig3": "0347e6d59e7314558229f03c12bbafeb12e05403854043adfb54d2d3bc56ecdf",
        "fig4": "34b5a9dae95f5683f33c07acf9b6ac95d54227347fcb7e4b7d3f7fd8fa2f004f",
        "slope": "277b5fda1804e50fcdab16548392048234fbadd8a2bdc55dd067c490c21e9ab6",
        "small_hopper": "3286c5bf89d1bdf7ef3f59485bf6042a6d8334436ea17e556515ffd9c4b6b397",
        "two_discs": "49045c1d08ee03ce75366c70f95c836af475eb0a79fc21d9684b0a8250d9c3f3",
    },
    "numpy 2.4.6, x86_64, baseline X86_V2": {
        "fig1": "7fc9c35275ff8f63ed8113485a6e178e795e229727db20eda272024d81e6d253",
        "fig2": "d70cc23780cab2038086420a43a9569e5211160201b416686fdbf4ab257ef459",
        "fig3": "0347e6d59e7314558229f03c12bbafeb12e05403854043adfb54d2d3bc56ecdf",
        "fig4": "9d79fe5a4d794ef111fa9295383f450214b669cc2c5910c1a6066f2718906d2f",
        "slope": "038fae55c748455b435d986160ad2b0939cebca06ee4f5a4cab5eeda8724de8a",
        "small_hopper": "adbe19c302f5bf48d0286ed0b6efda21beb504525a393dfcd45c16e8d3692b09",
        "two_discs": "49045c1d08ee03ce75366c70f95c836af475eb0a79fc21d9684b0a8250d9c3f3",
    },
}


def state_sha256(name: str) -> str:
    """The scene's hash after its pinned steps, with no observers (they never change a run)."""
    scene = granflow.load_scene(name, [f"scene.steps={STEPS[name]}"])
    scene = scene.with_overrides(observers={})
    sim = granflow.Simulation(scene)
    sim.run()
    return sim.state_sha256()


HERE = platform_key()


@pytest.mark.skipif(
    HERE not in PINNED, reason=f"no pins for this platform ({HERE}); pinned: {'; '.join(PINNED)}"
)
@pytest.mark.parametrize("name", sorted(STEPS))
def test_default_runs_keep_their_bits(name: str) -> None:
    assert state_sha256(name) == PINNED[HERE][name]


def test_every_platform_pins_every_scene() -> None:
    for platform, pins in PINNED.items():
        assert set(pins) == set(STEPS), platform


if __name__ == "__main__":
    print(f'    "{HERE}": {{')
    for scene in sorted(STEPS):
        print(f'        "{scene}": "{state_sha256(scene)}",')
    print("    },")
