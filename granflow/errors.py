"""Error types that the CLI maps to exit codes: bad input (2) and unstable runs (3)."""

from __future__ import annotations

from typing import Any

from .numbers import apart


class GranflowError(Exception):
    """Base class of every error granflow raises on purpose."""

    exit_code = 1


class SceneError(GranflowError, ValueError):
    """A scene field holds a value granflow cannot use; names the field and the value."""

    exit_code = 2

    def __init__(self, field: str, value: Any, reason: str) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"{field} = {value!r}: {reason}")


class PluginError(GranflowError):
    """A plugin is unknown, misspelled or registered twice."""

    exit_code = 2


class InstabilityError(GranflowError, FloatingPointError):
    """The run left the regime where the integration can be trusted."""

    exit_code = 3

    def __init__(
        self,
        step: int,
        reason: str,
        suggested_dt: float | None = None,
        basis: str = "",
        dt: float | None = None,
    ) -> None:
        self.step = step
        self.reason = reason
        self.suggested_dt = suggested_dt
        why = f" ({basis})" if basis else ""
        hint = ""
        if suggested_dt and dt:  # the present dt beside it, in digits that tell them apart
            suggested, present = apart(suggested_dt, dt)
            hint = f"; try dt <= {suggested} instead of {present}{why}"
        elif suggested_dt:
            hint = f"; try dt <= {suggested_dt:.3g}{why}"
        super().__init__(f"unstable at step {step}: {reason}{hint}")


def require(condition: bool, field: str, value: Any, reason: str) -> None:
    """Raise SceneError(field, value, reason) unless condition holds."""
    if not condition:
        raise SceneError(field, value, reason)
