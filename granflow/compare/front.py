"""The Pareto front of cost against error: the points no other point beats in both."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def pareto_front(cost: ArrayLike, error: ArrayLike) -> np.ndarray:
    """True where a point (finite cost and error) is on the front: no other finite point is
    at least as good in both and better in one. Points with a NaN or an infinity are never
    on it and dominate nothing."""
    c, e = np.asarray(cost, float), np.asarray(error, float)
    finite = np.isfinite(c) & np.isfinite(e)
    cf, ef = c[finite], e[finite]
    no_worse = (cf[None, :] <= cf[:, None]) & (ef[None, :] <= ef[:, None])
    better = (cf[None, :] < cf[:, None]) | (ef[None, :] < ef[:, None])
    on_front = np.zeros(len(c), bool)
    on_front[finite] = ~np.any(no_worse & better, axis=1)
    return on_front
