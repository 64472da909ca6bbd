"""The base classes the six kinds of plugin implement.

Every built-in and every user plugin subclasses one of these and is published by a hook in
``granflow.hookspec``; the plugin manager refuses a class that does not. They are abstract:
what a plugin must implement is an ``abstractmethod``, so a class that leaves one out cannot
be instantiated; everything else has a default. Hot-path methods receive whole arrays.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .triggers import Trigger

if TYPE_CHECKING:
    from .contacts import ContactBatch
    from .events import Event
    from .simulation import Simulation
    from .state import ParticleState

PHASES = ("normal", "normal_cap", "tangential", "tangential_cap")


class ForceLaw(ABC):
    """Adds scalar forces into ``contacts.fn`` (normal, repulsive > 0) and ``contacts.ft``.

    A law writes into these two arrays in place (``contacts.fn += f``, or a ufunc with
    ``out=contacts.ft``) and never replaces them: they are the group's own arrays, shared with
    the threads' chunks and the scatter, and assigning another array to one raises, stopping
    the run with an error naming the law.

    ``phase`` orders laws: "normal" laws run first, then "normal_cap" (laws that bound the
    normal force the others added), "tangential", and "tangential_cap" (such as a Coulomb
    criterion); within a phase, in the scene's order. ``history`` names
    per-contact columns the law needs; the engine allocates them only if some law asks.
    The fields are in the group's precision (``contacts.real``: float32 where the scene sets
    ``numerics.dtype``); ``contacts.scratch`` gives work arrays in it, and double values a law
    adds (``contacts.fn += x64``) are rounded to it as they are added.

    ``passive`` says that the law only stores energy in repulsive contacts (a spring) or takes
    it away (a dashpot, friction): the in-run energy check (``granflow.energy``) assumes it of
    every law, and is off, with a warning, in a scene with a law that does not say so (an
    attraction gives energy to the particles it pulls together).

    ``rolling`` says that the law adds rolling torques, on i, into ``contacts.tr`` (the
    reaction goes to the partner), reading the partners' spins ``contacts.omega_i`` and
    ``omega_j``: it needs a scene with ``[rotation]``, and the groups keep ``tr`` only when
    some law says so.
    """

    phase: str = "normal"  # the class's, or an instance's own where a parameter sets it
    history: ClassVar[tuple[str, ...]] = ()
    passive: ClassVar[bool] = False
    rolling: ClassVar[bool] = False

    @abstractmethod
    def add_forces(self, contacts: ContactBatch) -> None:
        """Add this law's forces on every contact of the batch into its ``fn`` and ``ft``."""

    def collision_scales(self, m_eff: float, speed: float) -> tuple[float, float] | None:
        """(collision time, peak stiffness dF/dxi) of a head-on impact, for the pre-flight
        stability check; ``None`` if this law sets no elastic scale."""
        return None

    def damping_rate(self) -> float:
        """Largest velocity-damping rate (1/s) the law adds; explicit schemes need it small."""
        return 0.0


@dataclass(frozen=True)
class Segment:
    """A straight wall from ``a`` to ``b``; ``side`` is the unit normal towards the flow
    (complex, or None when both sides are open). ``lip``, when given, is the unit vector
    from ``a`` to the centre of a wall model's first disc, whose surface then passes through
    ``a``: an edge such as a hopper's outlet stays exactly where the scene puts it."""

    a: complex
    b: complex
    side: complex | None = None
    tag: str = ""
    lip: complex | None = None


@dataclass
class WallSet:
    """What a wall model builds: fixed discs and/or exact segments, with friction flags."""

    disc_pos: np.ndarray = field(default_factory=lambda: np.empty(0, np.complex128))
    disc_diam: np.ndarray = field(default_factory=lambda: np.empty(0))
    disc_friction: np.ndarray = field(default_factory=lambda: np.empty(0))
    seg_a: np.ndarray = field(default_factory=lambda: np.empty(0, np.complex128))
    seg_b: np.ndarray = field(default_factory=lambda: np.empty(0, np.complex128))
    seg_friction: np.ndarray = field(default_factory=lambda: np.empty(0))


class WallModel(ABC):
    """Turns wall segments into fixed geometry the contact search indexes once."""

    @abstractmethod
    def build(self, segments: Sequence[Segment], rng: np.random.Generator, d0: float) -> WallSet:
        """The fixed discs and/or exact segments of ``segments`` (``d0``: the scene's diameter;
        every random draw from ``rng``)."""


class Integrator(ABC):
    """Advances positions and velocities around one force evaluation.

    ``before_forces`` must leave in ``state.vel`` the velocity the forces should see (the
    half-step velocity for velocity Verlet); ``after_forces`` finishes the step from
    ``state.acc``. ``stability_limit`` is the largest omega * dt the scheme tolerates on
    an undamped oscillator, ``damping_limit`` the largest rate * dt on a particle damped at
    ``rate`` (a velocity-proportional force). ``moves_after_forces`` says whether
    ``after_forces`` changes positions: where it does not, a step ends with the positions
    the neighbour list checked, which bounds how far a particle is from its place at the
    last rebuild (``Engine.particles_near``).

    An integrator that can advance rotation (a scene's ``[rotation]``) implements
    ``spin_before_forces`` and ``spin_after_forces``, the same scheme on ``state.omega``
    from ``state.alpha``; one that leaves them out is refused for such a scene.
    """

    stability_limit: ClassVar[float] = 2.0
    damping_limit: ClassVar[float] = 2.0
    moves_after_forces: ClassVar[bool] = True

    def bind(self, state: ParticleState, dt: float) -> None:
        """Allocate any extra per-particle columns (``state.add_column``)."""

    @abstractmethod
    def before_forces(self, state: ParticleState, dt: float) -> None:
        """The part of the step before the forces: leaves in ``state.vel`` the velocity the
        forces see."""

    @abstractmethod
    def after_forces(self, state: ParticleState, dt: float) -> None:
        """The rest of the step, from the accelerations in ``state.acc``."""

    def spin_before_forces(self, state: ParticleState, dt: float) -> None:
        """``before_forces`` for the spins: leaves in ``state.omega`` the angular velocity
        the forces see (called after ``before_forces``, with rotation only)."""
        raise NotImplementedError(f"{type(self).__name__} does not integrate rotation")

    def spin_after_forces(self, state: ParticleState, dt: float) -> None:
        """``after_forces`` for the spins, from ``state.alpha`` (after ``after_forces``)."""
        raise NotImplementedError(f"{type(self).__name__} does not integrate rotation")

    @property
    def integrates_rotation(self) -> bool:
        """Whether this integrator implements the two spin methods."""
        cls = type(self)
        return (
            cls.spin_before_forces is not Integrator.spin_before_forces
            and cls.spin_after_forces is not Integrator.spin_after_forces
        )

    def checkpoint_state(self) -> dict[str, Any]:
        """Scalars a checkpoint must keep (per-particle data belongs in state columns)."""
        return {}

    def restore_state(self, saved: dict[str, Any]) -> None:
        """Inverse of ``checkpoint_state``."""


class Source(ABC):
    """Inserts or removes particles (sources and sinks) at the steps its trigger names."""

    trigger: Trigger | None = None

    def bind(self, simulation: Simulation) -> None:
        """Called once when the simulation is built."""

    @abstractmethod
    def apply(self, simulation: Simulation) -> None:
        """Called at each step the trigger fires: insert through ``simulation.insert``,
        remove through ``simulation.discharge``."""

    def on_event(self, simulation: Simulation, event: Event) -> None:
        """Called for every event of the run."""

    def checkpoint_state(self) -> dict[str, Any]:
        """Counters a checkpoint must keep (JSON-able)."""
        return {}

    def restore_state(self, saved: dict[str, Any]) -> None:
        """Inverse of ``checkpoint_state``."""


class Controller(ABC):
    """Decides the course of a run from what it sees: emits events of the run
    (``simulation.emit``) and ends it (``simulation.stop``), at the steps its trigger names
    and at its events. It moves no particle (inserting and removing is a ``Source``'s).
    Each step, controllers are called after the sources and before the observers. Every
    callback has a default that does nothing, so none is abstract."""

    trigger: Trigger | None = None

    def bind(self, simulation: Simulation) -> None:
        """Called once when the simulation is built, before anything runs or is written."""

    def control(self, simulation: Simulation) -> None:
        """Called at each step the trigger fires."""

    def on_event(self, simulation: Simulation, event: Event) -> None:
        """Called for every event of the run."""

    def checkpoint_state(self) -> dict[str, Any]:
        """What it remembers (JSON-able values and numpy arrays), so that a resumed run goes
        on as the uninterrupted one would: the same events, the same stop."""
        return {}

    def restore_state(self, saved: dict[str, Any]) -> None:
        """Inverse of ``checkpoint_state``; called on a resumed run after ``bind``."""


class Observer(ABC):
    """Reads the run at the steps its trigger names and at its events; never changes it.

    The run holds observers to it: while an observer's hook runs, the simulation refuses to
    emit an event, stop the run, insert or discharge particles or change the walls
    (``PluginError``, naming the observer); what may do so is a ``Controller`` or a
    ``Source``. An observer may ``publish`` measurements and ``note`` what it did (a
    checkpoint written), which change nothing of the run. The arrays it reads are the
    run's own: it copies what it keeps and writes none. Every callback has a default that
    does nothing: an observer overrides the ones it needs (``observe`` with a ``trigger``,
    ``on_event``, ``end``, ...), so none is abstract."""

    trigger: Trigger | None = None

    def bind(self, simulation: Simulation) -> None:
        """Called once when the simulation is built, before anything runs or is written:
        refuse (``SceneError``) what only the built run can tell is wrong, such as steps
        past its end."""

    def start(self, simulation: Simulation) -> None:
        """Called when the run starts, before the first step."""

    def observe(self, simulation: Simulation) -> None:
        """Called at each step the trigger fires."""

    def on_event(self, simulation: Simulation, event: Event) -> None:
        """Called for every event of the run."""

    def on_publish(self, simulation: Simulation, topic: str, values: dict[str, Any]) -> None:
        """Called when an observer publishes a measurement (recorders keep them)."""

    def end(self, simulation: Simulation, summary: dict[str, Any]) -> None:
        """Called once the run has ended, with its summary."""

    def checkpoint_state(self) -> dict[str, Any]:
        """What it has gathered (JSON-able values and numpy arrays), so that from the resume
        step on a resumed run's observer produces what the uninterrupted run's does (a
        partial average, the frames kept so far). The default, nothing, makes it start anew
        on a resumed run, seeing the resume step again: a recorder's new record."""
        return {}

    def restore_state(self, saved: dict[str, Any]) -> None:
        """Inverse of ``checkpoint_state``; called on a resumed run after ``bind`` and before
        ``start``, and only when the scene gives the observer the table it had."""
