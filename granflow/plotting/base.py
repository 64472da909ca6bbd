"""What every figure shares: matplotlib without a display, and discs drawn to scale."""

from __future__ import annotations

from types import ModuleType

import numpy as np

from ..errors import GranflowError


def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the Agg backend, or a GranflowError saying how to get it."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise GranflowError("figures need matplotlib: pip install 'granflow[plot]'") from exc
    return plt


def draw_discs(ax, pos: np.ndarray, diam: np.ndarray, color: str) -> None:  # noqa: ANN001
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
