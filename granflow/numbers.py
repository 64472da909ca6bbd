"""Numbers in messages: values a message compares, printed with the digits that tell them
apart ("dt 0.0013304 exceeds the limit 0.0013301", never "0.00133 exceeds 0.00133")."""

from __future__ import annotations

DIGITS = 3  # significant digits where they are enough
MAX_DIGITS = 17  # enough for any two different doubles


def apart(*values: float, digits: int = DIGITS) -> tuple[str, ...]:
    """``values`` in ``g`` format with the fewest significant digits (at least ``digits``)
    that print different values differently."""
    distinct = len(set(values))
    for n in range(digits, MAX_DIGITS + 1):
        texts = tuple(f"{v:.{n}g}" for v in values)
        if len(set(texts)) == distinct:
            return texts
    return texts


def over(value: float, limit: float) -> str:
    """How far ``value`` is past ``limit``, in per cent of it, in two significant digits."""
    return f"{100.0 * (value / limit - 1.0):.2g} %"
