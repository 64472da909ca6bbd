"""The one rule from numbers to words, which every claim's verdict uses.

A claim states a number (the same as a reference), a direction (lower or higher than a
reference) or a difference (different from a reference). Measured against it, with the two
errors combined in quadrature (sigma):

- "same" is reproduced when the two differ by less than ``AGREE_SIGMAS`` sigma;
- "lower" and "higher" when they differ by more than ``AGREE_SIGMAS`` sigma in that direction;
- "different" when they differ by more than ``AGREE_SIGMAS`` sigma either way.

Each part says what it found in words that follow from the numbers alone: "agrees" or
"differs" by so many sigma, "reduced by 30 %" or "increased by 13 %" against another
measurement ("below" or "above" a fixed number), "not reduced" where the difference is within
the errors. A claim of several parts is "reproduced" when every decided part is, "not
reproduced" when none is, and "partly reproduced" otherwise; "not decidable" without a
decided part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from ..ensemble import Estimate

AGREE_SIGMAS = 2.0  # two numbers differ when they are this many combined errors apart
Expected = Literal["same", "lower", "higher", "different"]
Reference = Estimate | tuple[float | None, float | None]


def fmt(value: Any, digits: int = 3) -> str:
    """A number to ``digits`` significant digits, ``n/a`` for none or a non-finite one."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def pm(mean: Any, err: Any, digits: int = 3) -> str:
    """``mean ± err`` (the error to two digits; ``mean`` alone without one)."""
    return fmt(mean, digits) + ("" if err is None else f" ± {fmt(err, 2)}")


def sigmas(a: Estimate, b: Reference) -> float | None:
    """How many combined errors ``a`` lies above ``b`` (negative: below); None when either
    lacks a mean or an error."""
    mean_b, err_b = (b.mean, b.sem) if isinstance(b, Estimate) else b
    if a.mean is None or a.sem is None or mean_b is None or err_b is None:
        return None
    error = math.hypot(a.sem, err_b)
    difference = a.mean - mean_b
    if error == 0:
        return 0.0 if difference == 0 else math.copysign(math.inf, difference)
    return difference / error


def agree(a: Estimate, b: Reference) -> bool | None:
    """Whether ``a`` and ``b`` agree by the rule (None when either lacks an error)."""
    z = sigmas(a, b)
    return None if z is None else abs(z) < AGREE_SIGMAS


@dataclass(frozen=True)
class Part:
    """One part of a claim judged: what was compared, whether it reproduces (None: not
    decidable) and the words the rule gives it."""

    what: str
    reproduced: bool | None
    words: str

    def __str__(self) -> str:
        return f"{self.what}: {self.words}" if self.what else self.words


def _change(a: Estimate, b: Reference, z: float) -> str:
    """The words for a difference of ``z`` sigma: by how much, against a measurement, or
    above or below a fixed number."""
    mean_b = b.mean if isinstance(b, Estimate) else b[0]
    if isinstance(b, Estimate) and mean_b and a.mean is not None:
        change = 100.0 * (a.mean - mean_b) / abs(mean_b)
        return f"{'increased' if z > 0 else 'reduced'} by {abs(change):.0f} %"
    return "above" if z > 0 else "below"


def judge(
    what: str,
    measured: Estimate,
    reference: Reference,
    expected: Expected = "same",
    missing: str = "not decidable",
) -> Part:
    """``measured`` against ``reference`` by the rule, for a claim that expects them the
    same, ``measured`` lower or higher, or the two different; ``missing`` says why a part
    without a mean or an error is not decided."""
    z = sigmas(measured, reference)
    mean_b, err_b = (
        (reference.mean, reference.sem) if isinstance(reference, Estimate) else reference
    )
    numbers = f"{measured.text()} against {pm(mean_b, err_b or None)}"
    if z is None:
        return Part(what, None, f"{numbers}: {missing}" if measured.mean is not None else missing)
    apart = abs(z) >= AGREE_SIGMAS
    size = f"{abs(z):.1f} σ" if math.isfinite(z) else "∞ σ: both without scatter"
    if expected == "same" or (expected == "different"):
        ok = apart if expected == "different" else not apart
        return Part(what, ok, f"{numbers}: {'differs' if apart else 'agrees'} ({size})")
    wanted = 1.0 if expected == "higher" else -1.0
    if apart:
        return Part(what, z * wanted > 0, f"{numbers}: {_change(measured, reference, z)} ({size})")
    word = {"higher": "not increased", "lower": "not reduced"}[expected]
    if not isinstance(reference, Estimate):
        word = {"higher": "not above", "lower": "not below"}[expected]
    return Part(what, False, f"{numbers}: {word} ({size})")


def verdict(parts: list[Part]) -> str:
    """A claim's verdict from its parts: the rule's word, then each part's words."""
    decided = [p.reproduced for p in parts if p.reproduced is not None]
    if not decided:
        head = "not decidable"
    elif all(decided):
        head = "reproduced"
    elif not any(decided):
        head = "not reproduced"
    else:
        head = "partly reproduced"
    return f"{head}: " + "; ".join(str(p) for p in parts) if parts else head
