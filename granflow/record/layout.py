"""Where things go in the 2D view, in the scene's own lengths: the walls' extent, the colour
bar beside them and the visible range around both."""

from __future__ import annotations

import numpy as np

from .model import RunInfo

# The colour bar: its steps, its width and its gap from the walls, in the scene's lengths.
BAR_STEPS = 32
BAR_WIDTH = 2.0
BAR_GAP = 3.0
LABEL_ROOM = 0.12  # of the walls' width, right of the bar
LABEL_OFFSET = 0.08  # of the bar's length, above and below it
MARGIN = 0.03  # of the walls' larger extent, around the view


def wall_extent(info: RunInfo) -> tuple[complex, complex] | None:
    """The lower left and upper right corners around the walls (their discs' radii
    included), or None for a scene without walls."""
    if not (len(info.walls_pos) or len(info.segments)):
        return None
    z = np.concatenate((np.asarray(info.walls_pos), np.asarray(info.segments).ravel()))
    r = 0.5 * float(np.max(info.walls_diam, initial=0.0))
    return complex(z.real.min() - r, z.imag.min() - r), complex(z.real.max() + r, z.imag.max() + r)


def legend_ends(info: RunInfo) -> tuple[complex, complex] | None:
    """The bottom and the top of the colour bar: to the right of the walls, from a tenth
    to a half of their height; None without walls."""
    extent = wall_extent(info)
    if extent is None:
        return None
    low, high = extent
    x, h = high.real + BAR_GAP + 0.5 * BAR_WIDTH, high.imag - low.imag
    return complex(x, low.imag + 0.1 * h), complex(x, low.imag + 0.5 * h)


def view_range(info: RunInfo) -> tuple[complex, complex] | None:
    """The lower left and upper right corners of what the 2D view shows: the walls and the
    colour bar, with a margin; None without walls."""
    extent, ends = wall_extent(info), legend_ends(info)
    if extent is None or ends is None:
        return None
    low, high = extent
    margin = MARGIN * max(high.real - low.real, high.imag - low.imag)
    # Room for the labels, which are centred on the bar.
    right = ends[0].real + 0.5 * BAR_WIDTH + LABEL_ROOM * (high.real - low.real)
    return complex(low.real - margin, low.imag - margin), complex(
        right + margin, high.imag + margin
    )
