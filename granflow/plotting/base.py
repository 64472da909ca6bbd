"""What every figure shares: matplotlib without a display, and discs drawn to scale."""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np

from ..extras import require

if TYPE_CHECKING:
    from matplotlib.axes import Axes


def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the Agg backend, or a ``MissingExtra`` (an ImportError)
    saying how to get it."""
    require("plot", "figures")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_discs(ax: Axes, pos: np.ndarray, diam: np.ndarray, color: str) -> None:
    """Discs of the given diameters at ``pos`` (complex), drawn to scale on ``ax``."""
    from matplotlib.collections import EllipseCollection

    ax.add_collection(
        EllipseCollection(
            diam,
            diam,
            np.zeros_like(diam),
            units="xy",
            offsets=np.column_stack((pos.real, pos.imag)),
            offset_transform=ax.transData,
            facecolors=color,
            edgecolors="none",
        )
    )


def hopper_panel(
    ax: Any,
    walls: tuple[np.ndarray, np.ndarray],
    layers: list[tuple[np.ndarray, np.ndarray, str]],
    limits: tuple[float, float, float],
    title: str,
) -> None:
    """One snapshot of a hopper: the wall discs in grey, then each (positions, diameters,
    colour) layer, to scale, in x from -limits[0] to limits[0] and y from limits[1] to
    limits[2], without ticks."""
    draw_discs(ax, walls[0], walls[1], "0.35")
    for pos, diam, color in layers:
        draw_discs(ax, pos, diam, color)
    x_extent, y_bottom, y_top = limits
    ax.set_xlim(-x_extent, x_extent)
    ax.set_ylim(y_bottom, y_top)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=9)
