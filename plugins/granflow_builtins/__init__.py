"""granflow's built-in physics, control and measurement plugins, registered through the
``granflow`` entry-point group exactly as a user's package registers its own; the recorders
are a plugin of their own (``granflow_builtins.recording``)."""

from collections.abc import Callable
from typing import Any

from granflow import hookimpl

from . import controllers, forces, integrators, measure, observers, rolling, sources, walls


@hookimpl
def granflow_force_laws() -> dict[str, type]:
    return {
        "hertz": forces.Hertz,
        "hooke": forces.Hooke,
        "normal_dashpot": forces.NormalDashpot,
        "viscous_shear": forces.ViscousShear,
        "cundall": forces.Cundall,
        "rolling_resistance": rolling.RollingResistance,
    }


@hookimpl
def granflow_wall_models() -> dict[str, type]:
    return {"particle_wall": walls.ParticleWall, "line_wall": walls.LineWall}


@hookimpl
def granflow_integrators() -> dict[str, type]:
    return {
        "velocity_verlet": integrators.VelocityVerlet,
        "semi_implicit_euler": integrators.SemiImplicitEuler,
        "gear5": integrators.Gear5,
    }


@hookimpl
def granflow_sources() -> dict[str, type]:
    return {"outlet": sources.Outlet, "refill": sources.Refill}


@hookimpl
def granflow_controllers() -> dict[str, type]:
    return {"clogs": controllers.ClogController}


@hookimpl
def granflow_observers() -> dict[str, type]:
    return {"snapshots": observers.Snapshots, "density": measure.DensityProbe}


@hookimpl
def granflow_lammps_mappings() -> dict[type, Callable[..., Any]]:
    from .lammps import MAPPINGS  # here: only the exporter calls this hook

    return MAPPINGS


@hookimpl
def granflow_force_models() -> dict[str, dict[str, Any]]:
    from .compare import MODELS  # here: only granflow compare calls this hook

    return MODELS


@hookimpl
def granflow_closed_forms() -> dict[str, Callable[..., Any]]:
    from .compare import head_on

    return {"builtins": head_on}
