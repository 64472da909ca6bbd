"""granflow: two-dimensional granular flow by the discrete element method.

The core knows no force law: force laws, wall models, integrators, sources/sinks,
controllers and observers are plugins (see ``granflow.interfaces`` and ``granflow.hookspec``);
recorders are observers of the type ``granflow.Recorder``.
"""

__version__ = "0.1.0"

from typing import Any  # noqa: E402

from .contacts import ContactBatch  # noqa: E402
from .errors import GranflowError, InstabilityError, PluginError, SceneError  # noqa: E402
from .events import Event  # noqa: E402
from .hookspec import hookimpl  # noqa: E402
from .interfaces import (  # noqa: E402
    Controller,
    ForceLaw,
    Integrator,
    Observer,
    Segment,
    Source,
    WallModel,
    WallSet,
)
from .plugins import PluginManager, default_manager  # noqa: E402
from .record.recorder import LiveRecorder, Recorder  # noqa: E402
from .scene import Scene  # noqa: E402
from .simulation import Simulation  # noqa: E402
from .system import System  # noqa: E402
from .triggers import After, And, At, Or, Periodic  # noqa: E402


def load_scene(name_or_path: str, overrides: list[str] | None = None) -> Scene:
    """A built-in scene by name, or a TOML file, with ``KEY=VALUE`` overrides."""
    return Scene.load(name_or_path, overrides)


def sweep(spec: Any, client: Any = None, **options: Any) -> Any:
    """Run a study (``granflow.study.sweep``) and return its results as a ``pyarrow.Table``;
    Dask and pyarrow (the ``sweep`` extra) are imported only here, not by ``import granflow``."""
    from .study import sweep as run_study

    return run_study(spec, client=client, **options)


__all__ = [
    "After",
    "And",
    "At",
    "ContactBatch",
    "Controller",
    "Event",
    "ForceLaw",
    "GranflowError",
    "InstabilityError",
    "Integrator",
    "LiveRecorder",
    "Observer",
    "Or",
    "Periodic",
    "PluginError",
    "PluginManager",
    "Recorder",
    "Scene",
    "SceneError",
    "Segment",
    "Simulation",
    "Source",
    "System",
    "WallModel",
    "WallSet",
    "__version__",
    "default_manager",
    "hookimpl",
    "load_scene",
    "sweep",
]
