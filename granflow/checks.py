"""The run's stability checks: the pre-flight estimate before anything runs, then NaN,
overlap, runaway energy and speed at the steps ``stability.check_every`` names.

The estimate (``granflow.stability``) is of the run's start, so a checkpoint carries it: a
resumed run gives the advice the uninterrupted one gives. The energy budget
(``granflow.energy``) is taken at the first check and counts what sources bring and sinks
take; it is carried too.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict
from typing import Any

import numpy as np

from .energy import EnergyBudget
from .engine import Engine
from .errors import InstabilityError
from .numbers import apart
from .stability import LIMIT_MARGIN, Preflight, estimate
from .system import System
from .triggers import Periodic


def preflight_of(system: System, engine: Engine) -> Preflight:
    """The estimate at the scene's characteristic speed: free fall over everything's height
    plus the fastest particle, against the lightest particle (a d0 one if there is none)."""
    s, scene = system.state, system.scene
    segment_ys = [np.concatenate((a, b)).imag for a, b, _ in engine.line_walls.values()]
    ys = np.concatenate((s.pos.imag, s.pos_all[: s.n_walls].imag, *segment_ys))
    span = float(ys.max() - ys.min()) if len(ys) else 0.0
    speed = math.sqrt(2.0 * scene.gravity * span) + float(np.abs(s.vel).max(initial=0.0))
    speed = max(speed, 1e-6)
    m_min = float(s.mass.min(initial=system.masses(np.array([scene.d0]))[0]))
    inertia = None if engine.rotation is None else engine.rotation.factor
    return estimate(engine.force_laws, engine.integrator, scene.dt, 0.5 * m_min, speed, inertia)


class StabilityChecks:
    """When the checks run (``trigger``), what they allow, what they have seen (the largest
    overlap, the energy budget) and the pre-flight estimate their dt advice comes from."""

    def __init__(self, system: System, engine: Engine) -> None:
        scene = system.scene
        st = scene.table("stability")
        self.trigger = Periodic(int(st["check_every"]))
        self.mode = str(st["preflight"])
        self.mean_diameter = system.mean_diameter
        self.max_overlap_allowed = float(st["max_overlap"]) * system.mean_diameter
        self.preflight = preflight_of(system, engine)
        self.max_overlap = 0.0
        self.energy: EnergyBudget | None = None  # taken at the first check
        self.energy_checked = all(law.passive for law in engine.force_laws)
        # Past half the skin per step the neighbour list can miss contacts: a dt problem
        # whatever made the particle fast (a long fall is as good a reason as any).
        self.speed_limit = 0.5 * engine.neighbours.skin / scene.dt
        self._system, self._engine = system, engine
        self._preflight_checked = False

    def check_preflight(self) -> None:
        """Refuse (InstabilityError) or warn as ``stability.preflight`` says, once."""
        if self._preflight_checked:
            return
        self._preflight_checked = True
        pf, dt = self.preflight, self._engine.dt
        if pf.fatal and self.mode == "refuse":
            raise InstabilityError(0, pf.fatal, pf.suggested_dt, pf.suggested_basis, dt)
        if self.mode != "off":
            for message in pf.warnings + ([pf.fatal] if pf.fatal else []):
                warnings.warn(message, RuntimeWarning, stacklevel=3)

    def largest_overlap(self) -> float:
        """The largest overlap seen so far, as a share of the mean diameter."""
        return max(self.max_overlap, self._engine.window_overlap) / self.mean_diameter

    def transfer(self, index: np.ndarray, sign: float) -> None:
        """Particles ``index`` come into play (sign +1) or leave it (-1) with their energy."""
        if self.energy is not None:
            self.energy.transfer(self._system.state, index, self._system.scene.gravity, sign)

    def check(self, step: int) -> None:
        """Raise InstabilityError for non-finite values, an overlap past the limit, energy
        from nowhere, or a particle faster than the neighbour list can follow."""
        self.max_overlap = max(self.max_overlap, self._engine.window_overlap)
        window = self._engine.take_window_overlap()
        s, dt = self._system.state, self._engine.dt
        pf = self.preflight
        if pf.suggested_dt is not None and pf.suggested_dt < dt:
            suggestion, basis = pf.suggested_dt, pf.suggested_basis
        else:  # the estimate did not foresee this: it is no guide below the present dt
            suggestion, basis = 0.5 * dt, "half the present dt"
        if not (np.isfinite(s.pos).all() and np.isfinite(s.vel).all()):
            raise InstabilityError(
                step, "non-finite positions or velocities", suggestion, basis, dt
            )
        gain = self._energy_gain()
        if window > self.max_overlap_allowed:
            reached, limit = apart(
                window / self.mean_diameter, self.max_overlap_allowed / self.mean_diameter
            )
            overlap = f"overlap reached {reached} of a diameter (limit {limit})"
            if gain is not None and gain[0] <= gain[1]:  # sinking, not pumped: not dt
                raise InstabilityError(
                    step,
                    f"{overlap} while the particles gained no energy: the contacts are too "
                    "soft for the load, which no smaller dt cures (stiffen the normal force "
                    "law, or allow more with stability.max_overlap)",
                )
            raise InstabilityError(step, overlap, suggestion, basis, dt)
        self._check_energy(step, gain, suggestion, basis)
        self._check_speed(step)

    def _energy_gain(self) -> tuple[float, float] | None:
        """The energy the particles hold beyond what gravity, the sources and the contacts'
        stored energy account for, and its tolerance; None at the first check, which takes
        the budget, and where some force law is not ``passive``."""
        if not self.energy_checked:
            return None
        state, gravity = self._system.state, self._system.scene.gravity
        if self.energy is None:
            self.energy = EnergyBudget.take(state, gravity, self._engine.contact_groups)
            return None
        return self.energy.gained(state, gravity)

    def _check_energy(
        self, step: int, gain: tuple[float, float] | None, suggestion: float | None, basis: str
    ) -> None:
        """Stop a run whose particles hold more energy than the budget allows: the
        integration is adding energy, which a smaller dt cures."""
        if gain is None:
            return
        excess, tolerance = gain
        if excess > tolerance:
            gained, allowed = apart(excess, tolerance)
            raise InstabilityError(
                step,
                f"runaway energy: the particles hold {gained} more kinetic and potential "
                "energy than their start, the sources and the contacts' stored energy allow "
                f"(tolerance {allowed}): the integration is adding energy",
                suggestion,
                basis,
                self._engine.dt,
            )

    def _check_speed(self, step: int) -> None:
        """Stop a particle that moves more than half the skin per step, with the dt that
        keeps it under that at its speed."""
        s, dt = self._system.state, self._engine.dt
        speeds = np.abs(s.vel) * s.alive
        k = int(np.argmax(speeds)) if len(speeds) else 0
        speed = float(speeds[k]) if len(speeds) else 0.0
        if speed > self.speed_limit:
            half = 0.5 * self._engine.neighbours.skin
            moved, limit = apart(speed * dt, half)
            raise InstabilityError(
                step,
                f"particle {s.ids[k]} moves {moved} per step (speed {speed:.3g}), more than "
                f"half the skin ({limit}): the neighbour list would miss its contacts",
                LIMIT_MARGIN * half / speed,
                f"half the skin per step at speed {speed:.3g}, less a "
                f"{100 * (1 - LIMIT_MARGIN):.0f} % margin",
                dt,
            )

    def checkpoint_state(self) -> dict[str, Any]:
        """What the checks have seen and the pre-flight estimate, as JSON-able fields."""
        return {
            "max_overlap": self.max_overlap,
            "energy": None if self.energy is None else self.energy.to_dict(),
            "preflight": asdict(self.preflight),
        }

    def restore_state(self, saved: dict[str, Any]) -> None:
        """Inverse of ``checkpoint_state``."""
        self.max_overlap = float(saved["max_overlap"])
        self.energy = None if saved["energy"] is None else EnergyBudget(**saved["energy"])
        self.preflight = Preflight(**saved["preflight"])
