"""What a plugin is in LAMMPS, and how the force laws' parts compose into one model.

LAMMPS's ``pair_style granular`` composes a contact model from sub-models (normal, damping,
tangential, ...), each owning its coefficients. granflow's plugins are described the same
way, by the mapping of their class (``granflow_lammps_mappings``, read by
``lammps_mappings``) to one of these parts:

- a force law -> ``LammpsContact``: the sub-models the law fills and their coefficients;
  ``PairModel.compose`` adds up the laws' parts in the order they run.
- a wall model (with the walls it built) -> ``FrozenDiscs``: the wall discs as atoms held by
  ``fix freeze``.
- an integrator -> the style of the fix that integrates as it does (``"nve"``).
- a source -> ``Evaporate``: a sink deleting the particles below a height.

A class without a mapping has no LAMMPS equivalent; a mapping that has one only for some of
its plugin's parameters raises ``NotExpressible`` for the others.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SceneError

NO_CAP_MU = 1.0e30  # a viscous shear force that granflow never caps
NORMAL_MODELS = {"hertz": "xi^1.5", "hooke": "xi"}  # LAMMPS name: power of the overlap


def num(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


class NotExpressible(Exception):
    """Raised by a plugin's LAMMPS mapping: parameter ``param`` = ``value`` has no LAMMPS
    equivalent, for ``reason``."""

    def __init__(self, param: str, value: Any, reason: str) -> None:
        self.param = param
        self.value = value
        self.reason = reason
        super().__init__(f"{param} = {value!r}: {reason}")


@dataclass(frozen=True)
class NormalModel:
    """An elastic normal force: LAMMPS's ``hertz`` for F_n = Y xi^1.5, ``hooke`` for
    F_n = k xi. ``symbol`` names the stiffness in the script's comments ("Y", "k")."""

    name: str
    stiffness: float
    symbol: str = "k"

    def __post_init__(self) -> None:
        if self.name not in NORMAL_MODELS:
            raise ValueError(f"normal model {self.name!r}: one of {', '.join(NORMAL_MODELS)}")

    @property
    def per_pair(self) -> bool:
        """Whether k_n depends on the radii (LAMMPS's hertz is k_n sqrt(R_eff) xi^1.5)."""
        return self.name == "hertz"

    @property
    def formula(self) -> str:
        """The law as granflow writes it, for the script's comments."""
        return f"{self.symbol} {NORMAL_MODELS[self.name]}"

    def k_n(self, d_a: float, d_b: float) -> float:
        """LAMMPS's k_n for a pair of diameters, giving this law's force exactly."""
        if not self.per_pair:
            return self.stiffness
        r_a, r_b = 0.5 * d_a, 0.5 * d_b
        return self.stiffness / math.sqrt(r_a * r_b / (r_a + r_b))


@dataclass(frozen=True)
class TangentialSpring:
    """A Cundall-Strack spring ``k_s`` capped at ``mu`` ``|F_n|`` (LAMMPS's linear_history)."""

    k_s: float
    mu: float


@dataclass(frozen=True)
class LammpsContact:
    """One force law's share of a ``pair_style granular`` model; None leaves a part to others.

    ``damping``: eta_n0 of ``damping mass_velocity`` (F_n += eta_n0 m_eff v_n);
    ``limit_damping``: the total normal force is clipped at zero; ``tangential_damping``:
    gamma_s of F_t = -gamma_s m_eff v_t (LAMMPS scales it from eta_n0 by x_gamma_t).
    """

    normal: NormalModel | None = None
    damping: float | None = None
    limit_damping: bool = False
    tangential_damping: float | None = None
    spring: TangentialSpring | None = None


@dataclass(frozen=True)
class FrozenDiscs:
    """Wall discs as LAMMPS atoms held by ``fix freeze`` (infinite mass, no wall-wall pairs);
    ``frictional`` says for each disc whether tangential forces act against it."""

    frictional: np.ndarray


@dataclass(frozen=True)
class Evaporate:
    """A sink: the free particles below y = ``below`` are deleted every ``every`` steps."""

    below: float
    every: int


_SLOTS = {
    "normal": "normal elastic law",
    "damping": "normal damping",
    "tangential_damping": "tangential damping",
    "spring": "tangential spring",
}


@dataclass(frozen=True)
class PairModel:
    """The ``pair_style granular`` model of a scene, composed from its force laws' parts."""

    normal: NormalModel
    damping: float = 0.0
    limit_damping: bool = False
    tangential_damping: float = 0.0
    spring: TangentialSpring | None = None

    @classmethod
    def compose(cls, parts: Sequence[tuple[str, str, LammpsContact]]) -> PairModel:
        """The model of ``parts`` ((scene field, plugin class, part), in the order the laws
        run); refuses, naming field and class, a part LAMMPS cannot combine with the others."""
        filled: dict[str, tuple[str, str, Any]] = {}
        limit = False
        for field, plugin, part in parts:
            if part.normal is not None and limit:
                reason = f"{plugin}: must come before the law that clips the normal force"
                raise SceneError(field, part.normal.name, reason)
            for slot, what in _SLOTS.items():
                value = getattr(part, slot)
                if value is None:
                    continue
                if slot in filled:
                    shown = value.name if slot == "normal" else value
                    taken = filled[slot][0]
                    reason = f"{plugin}: LAMMPS takes one {what} per pair ({taken} has it)"
                    raise SceneError(field, shown, reason)
                filled[slot] = (field, plugin, value)
            limit = limit or part.limit_damping
        if "normal" not in filled:
            fields = [field for field, _, _ in parts]
            raise SceneError("forces", fields, "LAMMPS needs a normal law (hertz or hooke)")
        _, _, damping = filled.get("damping", ("", "", 0.0))
        shear_field, shear_plugin, shear = filled.get("tangential_damping", ("", "", 0.0))
        if shear > 0 and damping == 0:
            reason = "LAMMPS scales tangential damping from the normal one: needs it > 0"
            raise SceneError(shear_field, shear, f"{shear_plugin}: {reason}")
        return cls(
            normal=filled["normal"][2],
            damping=float(damping),
            limit_damping=limit,
            tangential_damping=float(shear),
            spring=filled.get("spring", ("", "", None))[2],
        )

    def pair_coeff(self, i: int, j: int, d_i: float, d_j: float, frictional: bool) -> str:
        """The ``pair_coeff`` line of atom types ``i``, ``j`` of representative diameters
        ``d_i``, ``d_j`` (``frictional``: tangential forces between them)."""
        k_n = self.normal.k_n(d_i, d_j)
        line = f"pair_coeff {i} {j} {self.normal.name} {num(k_n)} {num(self.damping)}"
        x_gamma_t = self.tangential_damping / self.damping if self.damping > 0 else 0.0
        if not frictional:
            line += " tangential linear_nohistory 0.0 0.0"
        elif self.spring is not None:
            s = self.spring
            line += f" tangential linear_history {num(s.k_s)} {num(x_gamma_t)} {num(s.mu)}"
        elif self.tangential_damping > 0:
            line += f" tangential linear_nohistory {num(x_gamma_t)} {num(NO_CAP_MU)}"
        else:
            line += " tangential linear_nohistory 0.0 0.0"
        line += " damping mass_velocity"
        if self.limit_damping:
            line += " limit_damping"
        return line
