"""How a weighted fit's errors follow from how well it fits: the one rule every weighted fit
(the Beverloo law, a spectrum's log-log slope) applies to its parameters' errors."""

from __future__ import annotations

import math


def error_scale(chi2_per_dof: float) -> float:
    """The factor a weighted fit's parameter errors are multiplied by: sqrt(chi2/dof) where
    the model misses its points by more than their errors (chi2/dof > 1), else 1, since a
    fit closer than the errors allow is no reason to trust it more.

    >>> error_scale(4.0), error_scale(0.5)
    (2.0, 1.0)
    """
    return math.sqrt(max(float(chi2_per_dof), 1.0))
