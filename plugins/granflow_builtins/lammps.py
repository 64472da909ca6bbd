"""How the built-in plugins are written for LAMMPS: the mappings the exporter reads through
the ``granflow_lammps_mappings`` hook (``granflow.hookspec``), each giving a plugin's part
(``granflow.export.lammps_model``). Only that hook imports this module, and only the exporter
calls it, so the physics modules never import ``granflow.export``. The built-ins without a
mapping (line walls, gear5, semi-implicit Euler, the refill) have no LAMMPS equivalent."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from granflow import WallSet
from granflow.export.lammps_model import (
    Evaporate,
    FrozenDiscs,
    LammpsContact,
    NormalModel,
    NotExpressible,
    TangentialSpring,
)

from .forces import Cundall, Hertz, Hooke, NormalDashpot, ViscousShear
from .integrators import VelocityVerlet
from .sources import Outlet
from .walls import ParticleWall


def hertz(law: Hertz) -> LammpsContact:
    return LammpsContact(normal=NormalModel("hertz", float(law.Y), "Y"))


def hooke(law: Hooke) -> LammpsContact:
    return LammpsContact(normal=NormalModel("hooke", float(law.k), "k"))


def normal_dashpot(law: NormalDashpot) -> LammpsContact:
    return LammpsContact(damping=float(law.gamma), limit_damping=bool(law.clip))


def viscous_shear(law: ViscousShear) -> LammpsContact:
    return LammpsContact(tangential_damping=float(law.gamma_s))


def cundall(law: Cundall) -> LammpsContact:
    return LammpsContact(spring=TangentialSpring(float(law.k_s), float(law.mu)))


def particle_wall(model: ParticleWall, walls: WallSet) -> FrozenDiscs:
    return FrozenDiscs(np.full(len(walls.disc_pos), bool(model.friction)))


def velocity_verlet(integrator: VelocityVerlet) -> str:
    return "nve"  # LAMMPS's fix nve is velocity Verlet too


def outlet(source: Outlet) -> Evaporate:
    if source.opens_at > 0:
        raise NotExpressible(
            "opens_at",
            source.opens_at,
            "the gate is a line wall, which LAMMPS's granular pair style cannot express",
        )
    return Evaporate(float(source.below), int(source.every))


MAPPINGS: dict[type, Callable[..., Any]] = {
    Hertz: hertz,
    Hooke: hooke,
    NormalDashpot: normal_dashpot,
    ViscousShear: viscous_shear,
    Cundall: cundall,
    ParticleWall: particle_wall,
    VelocityVerlet: velocity_verlet,
    Outlet: outlet,
}
