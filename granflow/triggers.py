"""Composable triggers: when an observer, source or check next wants to run.

Each trigger answers ``next_step(step)``: the first step >= ``step`` at which it fires, or
``None`` if never. The loop advances straight to the nearest one, so a trigger costs nothing
on the steps in between (the pattern of HOOMD-blue's triggers and OpenMM's reporters).
Triggers combine with ``|`` (either fires) and ``&`` (both fire at the same step):

>>> every_100 = Periodic(100, phase=50)
>>> every_100.next_step(51), every_100(150)
(150, True)
>>> (every_100 | At([7, 120])).next_step(8)
50
>>> (Periodic(4) & Periodic(6)).next_step(1)
12
>>> print(At([3]).next_step(4))
None
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable
from dataclasses import dataclass


class Trigger:
    """Base class: override ``next_step``."""

    def next_step(self, step: int) -> int | None:
        raise NotImplementedError

    def __call__(self, step: int) -> bool:
        return self.next_step(step) == step

    def every_step_from(self, step: int) -> bool:
        """Whether it fires at ``step`` and at every step after it (False where that is not
        known): the run then calls its plugin at each step without asking it."""
        return False

    def __or__(self, other: Trigger) -> Trigger:
        return Or((self, other))

    def __and__(self, other: Trigger) -> Trigger:
        return And((self, other))


@dataclass(frozen=True)
class Periodic(Trigger):
    """Fires at ``phase``, ``phase + period``, ..."""

    period: int
    phase: int = 0

    def __post_init__(self) -> None:
        if self.period < 1:
            raise ValueError(f"period must be >= 1, got {self.period}")

    def next_step(self, step: int) -> int:
        if step <= self.phase:
            return self.phase
        return self.phase + -(-(step - self.phase) // self.period) * self.period

    def every_step_from(self, step: int) -> bool:
        return self.period == 1 and step >= self.phase


@dataclass(frozen=True)
class At(Trigger):
    """Fires at each of the listed steps."""

    steps: tuple[int, ...]

    def __init__(self, steps: Iterable[int]) -> None:
        object.__setattr__(self, "steps", tuple(sorted(set(int(s) for s in steps))))

    def next_step(self, step: int) -> int | None:
        k = bisect.bisect_left(self.steps, step)
        return self.steps[k] if k < len(self.steps) else None


@dataclass(frozen=True)
class After(Trigger):
    """Fires at every step after ``start`` (exclusive)."""

    start: int

    def next_step(self, step: int) -> int:
        return max(step, self.start + 1)

    def every_step_from(self, step: int) -> bool:
        return step > self.start


@dataclass(frozen=True)
class Or(Trigger):
    """Fires when any of its triggers fires."""

    triggers: tuple[Trigger, ...]

    def next_step(self, step: int) -> int | None:
        nexts = [n for t in self.triggers if (n := t.next_step(step)) is not None]
        return min(nexts) if nexts else None

    def every_step_from(self, step: int) -> bool:
        return any(t.every_step_from(step) for t in self.triggers)


@dataclass(frozen=True)
class And(Trigger):
    """Fires when all of its triggers fire at the same step."""

    triggers: tuple[Trigger, ...]

    def next_step(self, step: int) -> int | None:
        candidate: int | None = step
        while candidate is not None:
            nexts: list[int] = []
            for t in self.triggers:
                n = t.next_step(candidate)
                if n is None:
                    return None
                nexts.append(n)
            top = max(nexts)
            if all(n == top for n in nexts):
                return top
            candidate = top
        return None

    def every_step_from(self, step: int) -> bool:
        return bool(self.triggers) and all(t.every_step_from(step) for t in self.triggers)


def periodic_or_at(every: int | None = None, at: Iterable[int] | None = None) -> Trigger:
    """The trigger a scene's ``every = k`` and/or ``at = [...]`` keys describe.

    >>> periodic_or_at(every=1000, at=[10])
    Or(triggers=(Periodic(period=1000, phase=0), At(steps=(10,))))
    """
    parts: list[Trigger] = []
    if every:
        parts.append(Periodic(int(every)))
    if at:
        parts.append(At(at))
    if not parts:
        raise ValueError("give 'every' or 'at'")
    return parts[0] if len(parts) == 1 else Or(tuple(parts))
