"""Wall models: rows of fixed discs (the paper's rough or smooth walls) and exact lines."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from granflow import Segment, WallModel, WallSet
from granflow.errors import SceneError
from granflow.params import Param, array_of, boolean, declare, positive_real

MAX_WALL_DISCS = 1_000_000  # past this a scene's walls are a typo, not a hopper
FRICTION = Param(boolean, "tangential forces against these walls (false: frictionless walls)")


class ParticleWall(WallModel):
    """Each segment becomes a row of touching fixed discs, diameters drawn at random from
    ``diameters`` (two values = rough, as in the paper; one = smooth). Disc centres sit
    ``max(diameters)/2`` behind the segment, on the side away from the flow, so the largest
    discs touch the segment line; where the segment has a ``lip`` (a hopper's outlet edge)
    the first disc sits beyond its start instead, its surface through the start point, so
    that the outlet between two walls is the gap the scene names. ``friction = false``
    switches off tangential forces against these walls alone. Diameters are in the scene's
    length unit.
    """

    @declare(
        diameters=Param(
            array_of(positive_real, min_length=1),
            "wall disc diameters drawn at random (one value: smooth walls)",
            "length",
        ),
        friction=FRICTION,
    )
    def __init__(self, diameters: Sequence[float] = (0.4, 0.8), friction: bool = True) -> None:
        self.diameters = np.asarray(diameters, float)
        self.friction = friction

    def build(self, segments: Sequence[Segment], rng: np.random.Generator, d0: float) -> WallSet:
        pos, diam = [], []
        r_max = 0.5 * float(self.diameters.max())
        total = sum(abs(seg.b - seg.a) for seg in segments)
        if total / float(self.diameters.min()) > MAX_WALL_DISCS:
            raise SceneError(
                "walls.diameters",
                self.diameters.tolist(),
                f"walls {total:.3g} long would need more than {MAX_WALL_DISCS:,} discs "
                "of these sizes",
            )
        for seg in segments:
            length = abs(seg.b - seg.a)
            direction = (seg.b - seg.a) / length
            count = int(np.ceil(length / self.diameters.min())) + 2
            d = rng.choice(self.diameters, size=count)
            along = np.concatenate(([0.0], np.cumsum(0.5 * (d[:-1] + d[1:]))))
            keep = along <= length
            offset = -seg.side * r_max if seg.side is not None else 0.0
            row = seg.a + offset + direction * along[keep]
            if seg.lip is not None:
                row[0] = seg.a + 0.5 * d[0] * seg.lip
            pos.append(row)
            diam.append(d[keep])
        pos_all = np.concatenate(pos)
        return WallSet(
            disc_pos=pos_all,
            disc_diam=np.concatenate(diam),
            disc_friction=np.full(len(pos_all), 1.0 if self.friction else 0.0),
        )


class LineWall(WallModel):
    """Each segment is an exact line; a touching particle feels the forces of a disc of
    diameter d0 and infinite mass at the contact point."""

    @declare(friction=FRICTION)
    def __init__(self, friction: bool = True) -> None:
        self.friction = friction

    def build(self, segments: Sequence[Segment], rng: np.random.Generator, d0: float) -> WallSet:
        return WallSet(
            seg_a=np.array([s.a for s in segments], np.complex128),
            seg_b=np.array([s.b for s in segments], np.complex128),
            seg_friction=np.full(len(segments), 1.0 if self.friction else 0.0),
        )
