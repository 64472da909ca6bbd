"""The paper's statement on rotation as a claim row: the Fig. 1 hopper without rotation
(the ``fig1`` ensemble, the paper's model) against the same seeds with it
(``fig1_rotation``), by the table's one rule (``verdict``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..ensemble import Estimate
from .verdict import judge, verdict

QUOTE = (
    "omission of the rotational degree of freedom for our model does only slightly change "
    "the results quantitatively"
)


def _estimate(n: dict[str, Any], key: str) -> Estimate:
    return Estimate(n[key], n[f"{key}_sem"], n["runs"])


def rotation_claim(numbers: dict[str, Any], add: Callable[..., None]) -> None:
    """The row, from ``numbers["rotation"]`` (``numbers.rotation_numbers``): the discharge
    rate and the particles left at 100,000 steps without and with rotation, the paired
    difference; reproduced where both are the same with rotation as without."""
    n = numbers.get("rotation")
    if n is None:
        return
    off, on = n["off"], n["on"]
    rate_off, rate_on = _estimate(off, "discharge_rate"), _estimate(on, "discharge_rate")
    left_off, left_on = _estimate(off, "left_at_100k"), _estimate(on, "left_at_100k")
    paired = Estimate(n["rate_difference"], n["rate_difference_sem"], len(n["paired_seeds"]))
    add(
        f'Rotation: "{QUOTE}"',
        f"fig1, {on['runs']} seeds, {on['duration_s']:.0f} s each, spheres' inertia: discharge "
        f"rate {rate_off.text()} /s without rotation and {rate_on.text()} /s with it (paired "
        f"difference {paired.text()}); left at 100,000 steps {left_off.text()} and "
        f"{left_on.text()}",
        verdict(
            [
                judge("discharge rate with rotation", rate_on, rate_off),
                judge("left at 100,000 steps with rotation", left_on, left_off),
            ]
        ),
        ["fig1", "fig1_rotation"],
        "fig1_rotation_outflow.png",
    )
