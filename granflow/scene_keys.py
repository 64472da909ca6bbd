"""Every core scene key, declared once as a ``Param``: its type and range, unit,
description, default and whether it changes the physics. A table the scene leaves out gets
the defaults of the sections in ``FILLED``; ``[hopper]`` and ``[particles]`` are checked
where given; plugin tables are declared by their plugins."""

from __future__ import annotations

from .contacts import PRECISIONS
from .params import (
    ABSENT,
    Param,
    array_of,
    integer,
    non_negative_real,
    one_of,
    or_word,
    positive_real,
    real,
    real_in,
    table_of,
    text,
)
from .plugins import KINDS
from .rotation import INERTIA

AUTO = "auto"  # neighbours.skin: chosen by measurement before the run

UNITS = {
    "paper": "lengths in d0, masses in the mass of a d0 particle, time in s (g = 10)",
    "si": "metres, kilograms, seconds; numbers are taken as given",
}

_XY = array_of(real, length=2)
_SEGMENT = table_of(
    a=Param(_XY, "one end", "length"),
    b=Param(_XY, "the other end", "length"),
    side=Param(_XY, "unit normal towards the flow (walls of discs sit behind it)", default=ABSENT),
    tag=Param(text, "a name for the segment", default=ABSENT),
)
UNIT_TOLERANCE = 1e-6  # |side| may differ from 1 by this much

# Every core key, declared once: its type and range, unit, description and default. A table
# the scene leaves out gets the defaults of the sections marked in FILLED; [hopper] and
# [particles] are checked where given. Plugin tables are declared by their plugins.
CORE: dict[str, dict[str, Param]] = {
    "scene": {
        "name": Param(
            text, "the run's name (its default output folder)", default="unnamed", physics=False
        ),
        "description": Param(text, "one line for `granflow scenes`", default=ABSENT, physics=False),
        "seed": Param(integer(low=0), "every random draw goes through this seed", default=0),
        "dt": Param(positive_real, "time step", "s"),
        "steps": Param(integer(low=1), "steps to run", physics=False),
        "units": Param(one_of(*UNITS), "how to read every number (a label)", default="paper"),
        "gravity": Param(non_negative_real, "magnitude, pointing -y", "length/s^2", default=10.0),
    },
    "hopper": {
        "theta": Param(
            real_in(0, 180, low_open=True, high_open=True),
            "full opening angle between the walls",
            "degrees",
        ),
        "outlet": Param(positive_real, "D: the gap between the walls' lower ends", "length"),
        "height": Param(positive_real, "height of the walls above the outlet", "length"),
    },
    "particles": {
        "count": Param(integer(low=0), "particles placed at random in the hopper", default=0),
        "diameter": Param(positive_real, "d0, the mean diameter", "length", default=1.0),
        "width": Param(real_in(0, 0.5), "relative width w of the Gaussian sizes", default=0.0),
        "mass": Param(positive_real, "mass of a d0 particle", "mass", default=1.0),
        "mass_law": Param(one_of("sphere", "disc"), "m ~ d^3 or d^2", default="sphere"),
        "region": Param(array_of(real, length=4), "[x0, x1, y0, y1] to place in", default=ABSENT),
        "placement": Param(
            one_of("random", "lattice"),
            "random (the default) or a dense triangular lattice at rest, lowest rows first",
            default=ABSENT,
        ),
        "squeeze": Param(
            non_negative_real,
            "lattice: overlap of adjacent rows at unit depth below the top, growing as "
            "depth^(2/3) (Hertz under the weight above), so a pile starts compressed",
            "length^(1/3)",
            default=ABSENT,
        ),
        "positions": Param(array_of(_XY), "explicit [x, y] per particle", "length", ABSENT),
        "velocities": Param(array_of(_XY), "[vx, vy] per position", "length/s", ABSENT),
        "diameters": Param(array_of(positive_real), "one per position", "length", ABSENT),
        "start_overlap": Param(
            real_in(0, 1),
            "positions: the largest overlap a pair may start with, a share of its mean "
            "diameter (default 1e-9: none; a pile started compressed on purpose raises it)",
            default=ABSENT,
        ),
    },
    "walls": {
        "model": Param(text, "wall model plugin", default="particle_wall"),
        "segments": Param(
            array_of(_SEGMENT), "straight walls: [[walls.segments]] a, b, side, tag", default=ABSENT
        ),
    },
    "integrator": {
        "name": Param(text, "integrator plugin", default="velocity_verlet"),
    },
    "neighbours": {
        "skin": Param(
            or_word(AUTO, positive_real),
            'Verlet skin (default 0.2 d0); "auto": measured before the run (granflow.tune)',
            "length",
            default=ABSENT,
        ),
        "sort_from": Param(
            integer(low=1),
            "particles from which each rebuild puts them in Z order (memory order)",
            default=ABSENT,
        ),
    },
    "numerics": {
        "dtype": Param(
            one_of(*PRECISIONS),
            "precision of the contact geometry, forces and history (positions stay double)",
            default=ABSENT,
        ),
        "threads": Param(
            integer(low=1),
            "threads that share the contact work of big groups (1: none; the bits are the same)",
            default=ABSENT,
            physics=False,
        ),
        "thread_from": Param(
            integer(low=1),
            "contacts from which a group is worked in chunks by the threads",
            default=ABSENT,
            physics=False,
        ),
    },
    "rotation": {
        "inertia": Param(
            one_of(*INERTIA),
            "moment of inertia: disc (m r^2 / 2) or sphere (2 m r^2 / 5); the default "
            "follows particles.mass_law",
            default=ABSENT,
        ),
    },
    "stability": {
        "max_overlap": Param(
            real_in(0, 1, low_open=True),
            "stop when an overlap passes this share of d",
            default=0.25,
        ),
        "check_every": Param(integer(low=1), "steps between stability checks", default=100),
        "preflight": Param(
            one_of("refuse", "warn", "off"), "what the pre-flight does", default="refuse"
        ),
    },
}
MAX_SKIN = 10.0  # in d0
DEFAULT_SKIN = 0.2  # in d0: the skin of every run that names none (the pins)
FILLED = ("scene", "walls", "integrator", "neighbours", "stability")
# Tables whose other keys are a plugin's parameters, checked by the plugin.
OPEN = {k.section for k in KINDS.values() if k.key is not None}
