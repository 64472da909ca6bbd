"""Numbers over an ensemble of seeds: the mean, the seed standard error (std with ddof = 1
over sqrt n) and the count, as every result states them. One value has a mean but no
standard error: None (null in JSON, NaN in a Parquet column, ``floats``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Estimate:
    """A mean over seeds, its seed standard error (None below two values) and n."""

    mean: float | None
    sem: float | None
    n: int

    @classmethod
    def of(cls, values: list[Any]) -> Estimate:
        """The estimate from the finite numbers among ``values`` (bools count as 0/1; None,
        NaN, infinities and anything that is not a number are left out)."""
        a = np.array([float(v) for v in values if number(v)], float)
        if not len(a):
            return cls(None, None, 0)
        sem = float(a.std(ddof=1) / math.sqrt(len(a))) if len(a) > 1 else None
        return cls(float(a.mean()), sem, len(a))

    def floats(self) -> tuple[float, float]:
        """(mean, sem) with NaN for what there is not, for a table's float columns."""
        return (
            math.nan if self.mean is None else self.mean,
            math.nan if self.sem is None else self.sem,
        )

    def text(self, digits: int = 3) -> str:
        """``mean ± sem`` (``mean`` alone from one value, ``n/a`` from none)."""
        if self.mean is None:
            return "n/a"
        if self.sem is None:
            return f"{self.mean:.{digits}g}"
        return f"{self.mean:.{digits}g} ± {self.sem:.2g}"


def number(value: Any) -> bool:
    """Whether ``value`` is a finite int or float (a bool counts as 0 or 1)."""
    return isinstance(value, int | float) and math.isfinite(float(value))


def seed_list(seeds: list[int]) -> str:
    """Seeds as runs of consecutive numbers.

    >>> seed_list([1, 2, 3, 5, 7, 8])
    '1–3, 5, 7–8'
    """
    parts: list[str] = []
    for seed in sorted(seeds):
        if parts and parts[-1].split("–")[-1] == str(seed - 1):
            parts[-1] = f"{parts[-1].split('–')[0]}–{seed}"
        else:
            parts.append(str(seed))
    return ", ".join(parts)
