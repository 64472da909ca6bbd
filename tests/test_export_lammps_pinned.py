"""The LAMMPS export of a small fixed scene, pinned byte for byte: how each plugin says what it
is in LAMMPS may change, the files it writes for the built-ins may not."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import granflow
from granflow.export import Exportable, export_lammps

GOLDEN = Path(__file__).parent / "data" / "lammps"

PINNED: dict[str, Any] = {
    "scene.name": "pinned",
    "scene.gravity": 10.0,
    "scene.dt": 1e-4,
    "scene.steps": 500,
    "particles.positions": [[-0.6, 0.3], [0.6, 0.5], [0.0, 1.6]],
    "particles.diameters": [1.0, 1.15, 0.9],
    "particles.velocities": [[0.5, 0.0], [-0.5, 0.1], [0.0, -0.25]],
    "walls.segments": [{"a": [-3.0, -1.0], "b": [3.0, -1.0], "side": [0.0, 1.0]}],
    "walls.diameters": [0.5],
    "sources.outlet": {"below": -3.0, "every": 20},
    "forces": {
        "hertz": {"Y": 1e6},
        "normal_dashpot": {"gamma": 500.0},
        "viscous_shear": {"gamma_s": 100.0},
        "cundall": {"k_s": 1000.0, "mu": 0.5},
    },
}

VARIANTS: dict[str, dict[str, Any]] = {
    "paper": {},
    "smooth_clip": {"walls.friction": False, "forces.normal_dashpot.clip": True},
    "hooke_viscous": {
        "forces": {
            "hooke": {"k": 5000.0},
            "normal_dashpot": {"gamma": 50.0},
            "viscous_shear": {"gamma_s": 20.0},
        }
    },
    "hooke_elastic": {"forces": {"hooke": {"k": 5000.0}}},
}


def pinned_scene(**overrides: Any) -> granflow.Scene:
    """Three particles above a smooth row of wall discs with an outlet below (no randomness)."""
    scene = granflow.load_scene("two_discs").with_overrides(**PINNED)
    return scene.with_overrides(**overrides) if overrides else scene


def exported(sim: Exportable, out: Path) -> tuple[str, str]:
    """The script and data file written for ``sim``, the version replaced by ``VERSION``."""
    info = export_lammps(sim, out)
    version = f"granflow {granflow.__version__} "
    return (
        info.script.read_text().replace(version, "granflow VERSION "),
        info.data.read_text().replace(version, "granflow VERSION "),
    )


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_export_matches_pinned_files(variant, tmp_path):
    script, data = exported(Exportable.build(pinned_scene(**VARIANTS[variant])), tmp_path)
    assert script == (GOLDEN / f"{variant}.in").read_text()
    assert data == (GOLDEN / "pinned.data").read_text()
