"""The force accumulators of a contact batch: arrays the batch owns and force laws write
into in place, never replace (``ContactBatch.fn`` and ``ft``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np


class AccumulatorReplaced(AttributeError):
    """``fn`` or ``ft`` of a contact batch was given an array other than its own."""


class Accumulator:
    """A read-only array attribute that is written in place. Reading it reads the instance's
    own array (a descriptor without ``__get__``: no call on the hot path, unlike a
    property); assigning it accepts only that same array, which is what ``contacts.fn += f``
    assigns back, and refuses any other: the laws, the threads' chunks and the scatter all
    share the group's own. The batch sets it with ``ContactBatch._hold``."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    if TYPE_CHECKING:  # what a read gives, for type checkers (at run time: the instance's)

        def __get__(self, batch: Any, owner: type) -> np.ndarray: ...

    def __set__(self, batch: Any, value: np.ndarray) -> None:
        if value is not batch.__dict__.get(self.name):
            raise AccumulatorReplaced(
                f"contacts.{self.name} was replaced by another array: a force law writes into "
                f"fn and ft in place (contacts.{self.name} += f, or out=contacts.{self.name})"
            )
