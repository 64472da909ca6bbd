"""Exports of a built scene to other codes' input formats (no other code is imported)."""

from .exportable import Exportable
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
    "Exportable",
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
