"""What an export reads: a scene's particles and walls and the plugins that act on them, as
built or as a simulation holds them now; no run is assembled for it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..build import create_force_laws, create_integrator, create_plugins
from ..interfaces import ForceLaw, Integrator, Source, WallSet
from ..plugins import PluginManager, default_manager
from ..scene import Scene
from ..state import ParticleState
from ..system import System

if TYPE_CHECKING:
    from ..simulation import Simulation


@dataclass(frozen=True)
class Exportable:
    """What an export reads: the scene, its particles and walls, and the plugins that act
    on them (force laws, integrator, sources), with the step the particles are at and
    whether exact line walls are present."""

    scene: Scene
    plugins: PluginManager
    state: ParticleState
    walls: WallSet
    force_laws: list[ForceLaw]
    integrator: Integrator
    sources: list[Source]
    step: int = 0
    line_walls: bool = False

    @classmethod
    def build(cls, scene: Scene, plugins: PluginManager | None = None) -> Exportable:
        """``scene`` as granflow builds it at step 0: walls, particles and plugins, and
        nothing of a run (no contact lists, no observers)."""
        plugins = plugins or default_manager()
        system = System.build(scene, plugins)
        sources = create_plugins(plugins, "source", scene.table("sources"), "sources")
        return cls(
            scene,
            plugins,
            system.state,
            system.walls,
            create_force_laws(scene, plugins),
            create_integrator(scene, plugins),
            list(sources.values()),
            line_walls=bool(len(system.walls.seg_a)),
        )

    @classmethod
    def of(cls, sim: Simulation) -> Exportable:
        """A simulation as it stands now (its particles at its present step)."""
        return cls(
            sim.scene,
            sim.plugins,
            sim.state,
            sim.system.walls,
            sim.engine.force_laws,
            sim.engine.integrator,
            sim.sources,
            sim.step,
            bool(sim.engine.line_walls),
        )
