"""Exports of a built simulation to other codes' input formats (no other code is imported)."""

from .lammps import (
    AtomType,
    LammpsExportInfo,
    LammpsTypes,
    export_lammps,
    lammps_types,
    write_lammps,
)
from .lammps_model import (
    Evaporate,
    FrozenDiscs,
    LammpsContact,
    NormalModel,
    NotExpressible,
    TangentialSpring,
)

__all__ = [
    "AtomType",
    "Evaporate",
    "FrozenDiscs",
    "LammpsContact",
    "LammpsExportInfo",
    "LammpsTypes",
    "NormalModel",
    "NotExpressible",
    "TangentialSpring",
    "export_lammps",
    "lammps_types",
    "write_lammps",
]
