"""Building a run's parts from a scene: pure functions from a ``Scene`` and its random
generator to the walls, the particle state and the plugins.

``granflow.system.System`` puts the walls and particles together (the shape of HOOMD-blue's
``create_state_from_snapshot``), ``granflow.engine.Engine`` the force laws and the integrator,
``granflow.operations.Operations`` the sources, controllers and observers; nothing else in the
core builds anything. Every random draw goes through the generator in a fixed order (walls,
then diameters, then placement), so the same scene and seed build the same run.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from . import overlaps
from .errors import SceneError
from .geometry import FILL_LIMIT, Hopper, outlet_gap, place_lattice, place_random, segment_gap
from .interfaces import PHASES, ForceLaw, Integrator, Segment, WallModel, WallSet
from .plugins import PluginManager
from .scene import Scene
from .state import ParticleState

PLACEMENT_TIME_LIMIT = 300.0  # seconds: a scene that places slower is refused, not waited on


# -- walls --------------------------------------------------------------------------------
def wall_segments(scene: Scene, hopper: Hopper | None) -> list[Segment]:
    """The hopper's two walls and the scene's ``[[walls.segments]]``."""
    segments = hopper.segments() if hopper is not None else []
    for k, seg in enumerate(scene.table("walls").get("segments", [])):
        side = complex(*seg["side"]) if "side" in seg else None  # checked by the scene
        a, b = complex(*seg["a"]), complex(*seg["b"])
        segments.append(Segment(a, b, side, seg.get("tag", f"segment{k}")))
    return segments


def build_walls(
    scene: Scene, segments: list[Segment], plugins: PluginManager, rng: np.random.Generator
) -> WallSet:
    """The scene's wall model turns the segments into fixed discs and/or exact lines."""
    if not segments:
        return WallSet()
    params = {k: v for k, v in scene.table("walls").items() if k != "segments"}
    model: WallModel = plugins.create("wall_model", params.pop("model"), params, "walls")
    return model.build(segments, rng, scene.d0)


def measure_outlet_gap(hopper: Hopper | None, walls: WallSet) -> float | None:
    """The outlet as built: the narrowest gap between the walls' surfaces (a hopper's)."""
    if hopper is None:
        return None
    if len(walls.disc_pos):
        return outlet_gap(walls.disc_pos, walls.disc_diam)
    return segment_gap(walls.seg_a, walls.seg_b)


# -- particles ----------------------------------------------------------------------------
def masses(scene: Scene, diameters: np.ndarray) -> np.ndarray:
    """Masses by the scene's mass law: m(d0) * (d/d0)^3 (sphere) or ^2 (disc)."""
    p = scene.table("particles")
    exponent = 3.0 if p["mass_law"] == "sphere" else 2.0
    mass: float = p["mass"]
    return mass * (np.asarray(diameters, np.float64) / scene.d0) ** exponent


def warn_outside(hopper: Hopper | None, pos: np.ndarray, given: list[list[float]]) -> None:
    """Warn of explicit particles whose centres lie outside a hopper's walls or below its
    outlet: they fall past every wall, which a scene may want but seldom does."""
    if hopper is None or not len(pos):
        return
    outside = np.flatnonzero(~hopper.interior(0.0)(pos))
    if len(outside):
        first = ", ".join(str(list(given[k])) for k in outside[:3])
        more = ", ..." if len(outside) > 3 else ""
        warnings.warn(
            f"particles.positions: {len(outside)} of {len(pos)} particles lie outside the "
            f"hopper's walls or below its outlet ({first}{more})",
            RuntimeWarning,
            stacklevel=2,
        )


def warn_truncation(scene: Scene) -> None:
    """Say so when the Gaussian's lower cut, 1 - 2w, falls below 0.1 d0 and the sizes are
    cut at 0.1 d0 instead (``draw_diameters``)."""
    w = scene.table("particles")["width"]
    if 1 - 2 * w < 0.1:
        warnings.warn(
            f"particles.width = {w!r}: the diameters are cut at 0.1 d0, not at "
            f"1 - 2w = {1 - 2 * w:.3g} d0",
            RuntimeWarning,
            stacklevel=2,
        )


def draw_diameters(scene: Scene, rng: np.random.Generator, count: int) -> np.ndarray:
    """Diameters from the scene's distribution: d0, or Gaussian of relative width w
    truncated at two widths (and at 0.1 d0)."""
    d0, w = scene.d0, scene.table("particles")["width"]
    d = np.full(count, d0)
    if w > 0:
        lo, hi = max(d0 * (1 - 2 * w), 0.1 * d0), d0 * (1 + 2 * w)
        bad = np.ones(count, bool)
        while bad.any():
            d[bad] = d0 * (1.0 + w * rng.standard_normal(int(bad.sum())))
            bad = (d < lo) | (d > hi)
    return d


def build_particles(
    scene: Scene,
    hopper: Hopper | None,
    walls: WallSet,
    rng: np.random.Generator,
    placing: Callable[[int, int], None] | None = None,
) -> tuple[ParticleState, float]:
    """The particle state at step 0 (explicit positions, or ``count`` placed at random at
    rest, or on a lattice) and the particles' mean diameter; explicit particles that overlap
    are refused unless ``particles.start_overlap`` allows it."""
    p = scene.table("particles")
    if "positions" in p:
        pos = np.array([complex(*xy) for xy in p["positions"]], np.complex128)
        vel = np.array([complex(*v) for v in p.get("velocities", [[0, 0]] * len(pos))])
        diam = np.asarray(p.get("diameters", [scene.d0] * len(pos)), float)
        max_overlap = float(scene.table("stability")["max_overlap"])
        overlaps.check_start(p, pos, diam, walls, max_overlap)
        warn_outside(hopper, pos, p["positions"])
    elif p.get("placement") == "lattice":
        warn_truncation(scene)
        diam = draw_diameters(scene, rng, p["count"])
        pos = lattice_positions(scene, hopper, walls, diam)
        vel = np.zeros(len(pos), np.complex128)
    else:
        count = p["count"]
        if count:
            warn_truncation(scene)
        d_min = max(1 - 2 * p["width"], 0.1) * scene.d0  # draw_diameters' lower cut
        check_fill(scene, hopper, walls, count * 0.25 * math.pi * d_min**2, count)
        diam = draw_diameters(scene, rng, count)
        check_fill(scene, hopper, walls, float(np.sum(0.25 * math.pi * diam**2)), count)
        pos, diam = random_positions(scene, hopper, walls, diam, rng, placing)
        vel = np.zeros(count, np.complex128)
    capacity = int(1.25 * len(pos)) + 64
    state = ParticleState(walls.disc_pos, walls.disc_diam, capacity)
    state.insert(pos, diam, masses(scene, diam), vel)
    state.acc[:] = complex(0.0, -scene.gravity)
    return state, float(diam.mean()) if len(diam) else scene.d0


def region(particles: dict[str, Any]) -> tuple[float, float, float, float]:
    """``particles.region``, (x0, x1, y0, y1): four reals, checked by the scene."""
    x0, x1, y0, y1 = (float(v) for v in particles["region"])
    return x0, x1, y0, y1


def check_fill(
    scene: Scene, hopper: Hopper | None, walls: WallSet, needed: float, count: int
) -> None:
    """Refuse at once particles whose area ``needed`` random placement cannot fit."""
    p = scene.table("particles")
    if "region" in p:
        x0, x1, y0, y1 = region(p)
        room = (x1 - x0) * (y1 - y0)
    elif hopper is not None:  # the wedge inside the wall discs, above the outlet
        wall_d = float(walls.disc_diam.max(initial=0.0))
        room = hopper.area(2.0 * scene.d0, hopper.height, wall_d)
    else:
        return
    if needed > FILL_LIMIT * room:
        share = 100 * needed / room if room > 0 else math.inf
        raise SceneError(
            "particles.count",
            count,
            f"cannot fit: their area {needed:.4g} is {share:.0f} % of the {room:.4g} they "
            f"may fill, and random placement fills at most {100 * FILL_LIMIT:.0f} %",
        )


def lattice_positions(
    scene: Scene, hopper: Hopper | None, walls: WallSet, diam: np.ndarray
) -> np.ndarray:
    """Sites of a triangular lattice (``place_lattice``) in ``particles.region`` or in the
    hopper from just above y = 0 up (where a floor's largest discs end), clear of its walls,
    one per diameter."""
    p = scene.table("particles")
    gap = 1e-3 * scene.d0
    inside = None
    if "region" in p:
        box = region(p)
    elif hopper is not None:
        box = hopper.box(2.0 * gap, hopper.height)  # clear of a floor's discs, tops at y = 0
        inside = hopper.interior(0.5 * float(diam.max(initial=0.0)) + gap)
    elif len(diam):
        raise SceneError("particles.region", None, "needed when the scene has no hopper")
    else:
        return np.empty(0, np.complex128)
    existing = (walls.disc_pos, walls.disc_diam) if len(walls.disc_pos) else None
    try:
        return place_lattice(diam, box, inside, existing, gap, float(p.get("squeeze", 0.0)))
    except ValueError as exc:
        raise SceneError("particles.count", len(diam), f"do not fit: {exc}") from None


def random_positions(
    scene: Scene,
    hopper: Hopper | None,
    walls: WallSet,
    diam: np.ndarray,
    rng: np.random.Generator,
    placing: Callable[[int, int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Non-overlapping random places in ``particles.region`` or in the hopper, clear of
    its walls; returns positions and diameters in placement order."""
    p = scene.table("particles")
    inside = None
    if "region" in p:
        box = region(p)
    elif hopper is not None:
        box = hopper.box(2.0 * scene.d0, hopper.height)
        wall_d = float(walls.disc_diam.max(initial=0.0))
        margin = 0.5 * float(diam.max(initial=0.0)) + wall_d + 0.05 * scene.d0
        inside = hopper.interior(margin)
    elif len(diam):
        raise SceneError("particles.region", None, "needed when the scene has no hopper")
    else:
        return np.empty(0, np.complex128), diam
    existing = (walls.disc_pos, walls.disc_diam) if len(walls.disc_pos) and inside is None else None
    try:
        return place_random(
            rng, diam, box, inside, existing, time_limit=PLACEMENT_TIME_LIMIT, progress=placing
        )
    except ValueError as exc:
        raise SceneError("particles.count", len(diam), f"do not fit: {exc}") from None


# -- plugins ------------------------------------------------------------------------------
def create_force_laws(scene: Scene, plugins: PluginManager) -> list[ForceLaw]:
    """The scene's force laws, ordered by phase (scene order within a phase)."""
    laws = list(create_plugins(plugins, "force_law", scene.table("forces"), "forces").values())
    for law in laws:
        if law.phase not in PHASES:
            raise SceneError(
                f"forces.{type(law).__name__}", law.phase, f"phase must be one of {PHASES}"
            )
    return sorted(laws, key=lambda law: PHASES.index(law.phase))


def create_integrator(scene: Scene, plugins: PluginManager) -> Integrator:
    """The scene's integrator with its parameters."""
    params = dict(scene.table("integrator"))
    integrator: Integrator = plugins.create("integrator", params.pop("name"), params, "integrator")
    return integrator


def create_plugins(
    plugins: PluginManager, kind: str, tables: dict[str, Any], section: str
) -> dict[str, Any]:
    """One plugin of ``kind`` per ``[section.NAME]`` table, by NAME, in the scene's order."""
    return {
        name: plugins.create(kind, name, dict(params), f"{section}.{name}")
        for name, params in tables.items()
    }
