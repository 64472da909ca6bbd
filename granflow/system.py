"""What a run acts on: the walls, the particles and the generator that drew them.

The shape of HOOMD-blue's ``State``: made from a scene (``System.build``: the walls, then
the diameters, then the placement, every draw from the scene's seed) or from a checkpoint
(``System.restore``: the walls drawn again as the scene draws them, the particles as they
were saved, the generator set to its saved state), never both: a resumed run places
nothing. The engine (``granflow.engine``) steps its particle state; the run's sources draw
from its generator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .build import (
    build_particles,
    build_walls,
    draw_diameters,
    masses,
    measure_outlet_gap,
    wall_segments,
)
from .geometry import Hopper
from .interfaces import WallSet
from .plugins import PluginManager
from .scene import Scene
from .state import ParticleState


@dataclass
class System:
    """A scene's walls (``walls``; ``hopper`` when it has one) and particles (``state``),
    and the generator every later draw goes through (``rng``). ``mean_diameter`` is that of
    the particles at step 0, the scale of the overlap check; ``outlet_gap`` the outlet as
    built."""

    scene: Scene
    rng: np.random.Generator
    hopper: Hopper | None
    walls: WallSet
    state: ParticleState
    mean_diameter: float
    outlet_gap: float | None

    @classmethod
    def build(
        cls,
        scene: Scene,
        plugins: PluginManager,
        placing: Callable[[int, int], None] | None = None,
    ) -> System:
        """The scene at step 0; ``placing(placed, total)`` hears of a long placement."""
        rng = np.random.default_rng(scene.seed)
        hopper, walls = _walls(scene, plugins, rng)
        state, mean_diameter = build_particles(scene, hopper, walls, rng, placing)
        return cls(
            scene, rng, hopper, walls, state, mean_diameter, measure_outlet_gap(hopper, walls)
        )

    @classmethod
    def restore(
        cls,
        scene: Scene,
        plugins: PluginManager,
        saved: dict[str, Any],
        arrays: dict[str, np.ndarray],
    ) -> System:
        """The system ``checkpoint_state`` saved: the walls are drawn again (the scene's
        first draws), then the particles are taken as saved and the generator is set to
        the state it had, so that every later draw is the one the run would have made."""
        rng = np.random.default_rng(scene.seed)
        hopper, walls = _walls(scene, plugins, rng)
        state = ParticleState.from_arrays(arrays)
        if state.n_walls != len(walls.disc_pos):
            raise ValueError(
                f"checkpoint has {state.n_walls} wall discs, this scene builds "
                f"{len(walls.disc_pos)}"
            )
        rng.bit_generator.state = saved["rng"]
        gap = measure_outlet_gap(hopper, walls)
        return cls(scene, rng, hopper, walls, state, float(saved["mean_diameter"]), gap)

    def checkpoint_state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(JSON-able fields, arrays): the generator's state, the mean diameter and every
        slot of the particle state."""
        saved = {"rng": self.rng.bit_generator.state, "mean_diameter": self.mean_diameter}
        return saved, self.state.to_arrays()

    def draw_diameters(self, count: int) -> np.ndarray:
        """Diameters from the scene's distribution, drawn from the run's generator (for
        particles a source inserts)."""
        return draw_diameters(self.scene, self.rng, count)

    def masses(self, diameters: np.ndarray) -> np.ndarray:
        """Masses of particles of ``diameters`` by the scene's mass law."""
        return masses(self.scene, diameters)


def _walls(
    scene: Scene, plugins: PluginManager, rng: np.random.Generator
) -> tuple[Hopper | None, WallSet]:
    hopper = Hopper.of(scene.data.get("hopper"))
    return hopper, build_walls(scene, wall_segments(scene, hopper), plugins, rng)
