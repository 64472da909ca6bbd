"""Controllers: what decides the course of a run from what it sees, by events and by ending
it; here the clogging of a hopper's outlet, and the blow that clears it."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from granflow import Controller, Event, Simulation
from granflow.analysis.arches import Arch, find_arch, lowest
from granflow.errors import SceneError
from granflow.events import DISCHARGED
from granflow.params import Param, declare, integer, non_negative_real, one_of, positive_real
from granflow.triggers import Periodic

UNCLOG_RULES = ("none", "remove_arch", "kick")
UNCLOGGED = "unclog"  # the reason of the discharges that break a clog: no avalanche counts them


class ClogController(Controller):
    """Emits ``clog_started`` when no particle has left for ``quiet`` seconds while particles
    remain (after the first discharge, so the initial fall is not a clog), and ``clog_ended``
    when the flow resumes. Each clog closes an ``avalanche`` event: the particles that left
    through the outlet since the previous clog (``size``), the time from the first of them to
    the last (``duration``), and the arch that stopped them (its particle ids, ``arch_count``
    and ``arch_span``; none found: count 0).

    ``unclog`` says how a clog is broken, so that one run holds a long series of avalanches:

    - ``"remove_arch"``: the arch's particles are taken out (discharged with the reason
      ``"unclog"``, which no avalanche counts; a refill puts them back at the top). Where no
      arch is found, the lowest particles go, as many as there are diameters in the outlet;
    - ``"kick"``: a blow of air through the outlet, as in the silo experiments: every
      particle less than ``kick_height`` outlet widths above the pile's lowest (the arch
      may stand well above the outlet in a narrow rough wedge) gets a velocity of
      random direction and size from the scene's generator (upwards between 0.5 and 1.5
      times ``kick``, sideways up to half of it either way);
    - ``"none"``: the clog stays until the flow resumes by itself.

    Until a particle leaves, the remedy is repeated every ``quiet`` seconds (after a kick,
    once the kicked particles have had time to fall back, 2 kick / g, as well). With
    ``stop_after`` > 0 a clog that lasts that long is a jam and ends the run; with
    ``avalanches`` > 0 the run ends once that many avalanches are logged. Checks every
    ``every`` steps."""

    @declare(
        quiet=Param(positive_real, "a clog: no particle has left for this long", "s"),
        every=Param(integer(low=1), "steps between checks"),
        stop_after=Param(non_negative_real, "end the run once clogged this long (0: never)", "s"),
        unclog=Param(one_of(*UNCLOG_RULES), "how a clog is broken: none, remove_arch or kick"),
        kick=Param(positive_real, "the kick's typical upward speed (unclog = kick)", "length/s"),
        kick_height=Param(positive_real, "kick the particles this many outlet widths up the pile"),
        avalanches=Param(integer(low=0), "end the run after this many avalanches (0: never)"),
    )
    def __init__(
        self,
        quiet: float = 0.5,
        every: int = 100,
        stop_after: float = 0.0,
        unclog: str = "none",
        kick: float = 5.0,
        kick_height: float = 2.0,
        avalanches: int = 0,
    ) -> None:
        self.quiet = quiet
        self.stop_after = stop_after
        self.unclog = unclog
        self.kick = kick
        self.kick_height = kick_height
        self.stop_at_avalanches = avalanches
        self.trigger = Periodic(every)
        self.last_discharge: float | None = None
        self.clogged = False
        self.clogs = 0
        self.avalanche = Avalanche()
        self.avalanches = 0
        self.last_unclog = 0.0
        self.unclogs = 0

    def bind(self, simulation: Simulation) -> None:
        self.hopper = simulation.system.hopper
        if self.unclog != "none" and self.hopper is None:
            raise SceneError("controllers.clogs.unclog", self.unclog, "needs a [hopper]")
        gravity = abs(simulation.scene.gravity)
        flight = 2.0 * self.kick / gravity if gravity > 0 and self.unclog == "kick" else 0.0
        self.again = flight + self.quiet  # s from one attempt to break a clog to the next

    def on_event(self, simulation: Simulation, event: Event) -> None:
        if event.type != DISCHARGED or event.data.get("reason") == UNCLOGGED:
            return
        self.last_discharge = event.t
        self.avalanche.add(len(event.ids), event.t)
        if self.clogged:
            self.clogged = False
            simulation.emit("clog_ended")

    def control(self, simulation: Simulation) -> None:
        if self.last_discharge is None or simulation.state.n_alive == 0:
            return
        quiet_for = simulation.time - self.last_discharge
        if self.clogged:
            if 0 < self.stop_after <= quiet_for:
                simulation.stop(f"jammed: no particle has left for {self.stop_after:g} s")
            elif self.unclog != "none" and simulation.time - self.last_unclog >= self.again:
                self._break(simulation, self._arch(simulation))
        elif quiet_for >= self.quiet:
            self.clogged = True
            self.clogs += 1
            simulation.emit("clog_started", since=self.last_discharge)
            arch = self._arch(simulation)
            if self._log_avalanche(simulation, arch) and self.unclog != "none":
                self._break(simulation, arch)

    def _arch(self, simulation: Simulation) -> tuple[np.ndarray, Arch | None]:
        """(rows of the particles in play, the arch among them: None where none is found)."""
        s = simulation.state
        live = np.flatnonzero(s.alive)
        if self.hopper is None:
            return live, None
        walls = s.pos_all[: s.n_walls], s.diam_all[: s.n_walls]
        return live, find_arch(s.pos[live], s.diam[live], self.hopper, *walls)

    def _log_avalanche(self, simulation: Simulation, found: tuple[np.ndarray, Arch | None]) -> bool:
        """The ``avalanche`` event of the flow this clog ended, with its arch; False when it
        was the last the run wanted (the run then stops)."""
        live, arch = found
        ids = simulation.state.ids[live[arch.rows]] if arch else np.empty(0, np.int64)
        simulation.emit(
            "avalanche",
            ids,
            size=self.avalanche.size,
            started=self.avalanche.first,
            duration=self.avalanche.duration,
            arch_count=0 if arch is None else arch.count,
            arch_span=None if arch is None else arch.span,
        )
        self.avalanche = Avalanche()
        self.avalanches += 1
        if 0 < self.stop_at_avalanches <= self.avalanches:
            simulation.stop(f"logged {self.avalanches} avalanches")
            return False
        return True

    def _break(self, simulation: Simulation, found: tuple[np.ndarray, Arch | None]) -> None:
        """One attempt at breaking the clog, by the ``unclog`` rule."""
        assert self.hopper is not None  # bind refuses a rule without a hopper
        s = simulation.state
        live, arch = found
        if self.unclog == "remove_arch":
            if arch is None:  # the lowest few, as many as fit across the outlet
                k = max(1, math.ceil(self.hopper.outlet / simulation.scene.d0))
                rows = live[np.argsort(s.pos.imag[live], kind="stable")[:k]]
            else:
                rows = live[arch.rows]
            simulation.discharge(rows, UNCLOGGED)
        else:
            foot = lowest(s.pos[live], s.diam[live])
            rows = live[s.pos.imag[live] < foot + self.kick_height * self.hopper.outlet]
            u = simulation.system.rng.uniform(-0.5, 0.5, (2, len(rows)))
            simulation.kick(rows, self.kick * (u[0] + 1j * (1.0 + u[1])))
        self.last_unclog = simulation.time
        self.unclogs += 1

    def checkpoint_state(self) -> dict[str, Any]:
        return {
            "last_discharge": self.last_discharge,
            "clogged": self.clogged,
            "clogs": self.clogs,
            "avalanche": dataclasses.asdict(self.avalanche),
            "avalanches": self.avalanches,
            "last_unclog": self.last_unclog,
            "unclogs": self.unclogs,
        }

    def restore_state(self, saved: dict[str, Any]) -> None:
        self.last_discharge = saved["last_discharge"]
        self.clogged = bool(saved["clogged"])
        self.clogs = int(saved["clogs"])
        self.avalanche = Avalanche(**saved["avalanche"])
        self.avalanches = int(saved["avalanches"])
        self.last_unclog = float(saved["last_unclog"])
        self.unclogs = int(saved["unclogs"])


@dataclasses.dataclass
class Avalanche:
    """The flow since the last clog: particles out, the first and the last time one left."""

    size: int = 0
    first: float | None = None
    last: float | None = None

    def add(self, count: int, t: float) -> None:
        self.size += count
        self.first = t if self.first is None else self.first
        self.last = t

    @property
    def duration(self) -> float:
        return 0.0 if self.first is None or self.last is None else self.last - self.first
