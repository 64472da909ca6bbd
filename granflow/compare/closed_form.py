"""What a head-on collision of two discs gives exactly, where a plugin knows it: the
contact time, the restitution and whether the energy is kept (``granflow_closed_forms``)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..interfaces import ForceLaw
    from ..plugins import PluginManager

HOOK = "granflow_closed_forms"


@dataclass(frozen=True)
class ClosedForm:
    """A head-on collision's exact outcome: the time the discs overlap, the ratio of the
    relative speeds after and before, and whether an elastic gas of these laws keeps its
    energy (then its energy drift has an exact answer too: none)."""

    contact_time: float
    restitution: float
    conserves_energy: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.contact_time) and self.contact_time > 0):
            raise ValueError(f"contact_time = {self.contact_time!r}: must be finite and > 0")
        if not math.isfinite(self.restitution):
            raise ValueError(f"restitution = {self.restitution!r}: must be finite")


def closed_form(
    plugins: PluginManager, laws: Sequence[ForceLaw], m_eff: float, speed: float
) -> ClosedForm | None:
    """The first plugin's closed form for ``laws`` meeting head-on at ``speed`` with reduced
    mass ``m_eff``, in registration order; None where no plugin knows one."""
    for _owner, functions in plugins.provided(HOOK):
        for function in functions.values():
            answer = function(laws, m_eff, speed)
            if answer is not None:
                if not isinstance(answer, ClosedForm):
                    raise TypeError(f"{function!r} gave a {type(answer).__name__}")
                return answer
    return None
