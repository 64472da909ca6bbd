"""What ``granflow compare`` runs: every model x integrator x dt x dtype x case, and each
model's converged run of every case (its first integrator, in double precision, at the
finest dt / REFINE), as plain data a worker can run."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import SceneError
from .cases import CASES
from .models import Model

if TYPE_CHECKING:
    from ..plugins import PluginManager

REFINE = 16  # the converged run's dt is the finest dt over this
DTYPES = ("float64", "float32")
SIZES: dict[str, dict[str, Any]] = {
    "quick": {"gas_seconds": 0.1, "hopper_seconds": 1.5, "hopper_from": 0.9},
    "full": {"gas_seconds": 1.0, "hopper_seconds": 2.5, "hopper_from": 1.0},
}
DEFAULTS: dict[str, dict[str, list[Any]]] = {
    "quick": {"integrators": ["velocity_verlet"], "dts": [2e-4, 4e-4]},
    "full": {
        "integrators": ["velocity_verlet", "semi_implicit_euler", "gear5"],
        "dts": [5e-5, 1e-4, 2e-4, 4e-4],
    },
}


@dataclass(frozen=True)
class Comparison:
    """The models and the grid they are compared on, checked when made."""

    models: list[Model]
    integrators: list[str]
    dts: list[float]
    dtypes: list[str]
    quick: bool = False

    def __post_init__(self) -> None:
        names = [m.name for m in self.models]
        for name in names:
            if names.count(name) > 1:
                raise SceneError("MODEL", name, "given twice (two models of one name)")
        for dt in self.dts:
            if not (math.isfinite(dt) and dt > 0):
                raise SceneError("--dt", dt, "must be finite and > 0")
        for option, values in (
            ("--dt", self.dts),
            ("--integrators", self.integrators),
            ("--dtype", self.dtypes),
        ):
            if len(set(values)) < len(values):
                raise SceneError(option, values, "given twice: each runs once")
        for dtype in self.dtypes:
            if dtype not in DTYPES:
                raise SceneError("--dtype", dtype, f"must be one of {', '.join(DTYPES)}")

    def check(self, plugins: PluginManager) -> None:
        """Refuse a model that could not run with one of its integrators or dtypes."""
        for model in self.models:
            for integrator in model.integrators(self.integrators):
                for dtype in self.dtypes:
                    model.check(integrator, dtype, plugins)

    @property
    def size(self) -> dict[str, Any]:
        return SIZES["quick" if self.quick else "full"]

    @property
    def reference_dt(self) -> float:
        return min(self.dts) / REFINE

    def tasks(self) -> list[dict[str, Any]]:
        """Every case to run, each ``{key, model, integrator, dt, dtype, case, tables,
        size, reference}``; the converged runs first (the longest)."""
        out = []
        for model in self.models:
            first = model.integrators(self.integrators)[0]
            for case in CASES:
                out.append(self._task(model, first, self.reference_dt, "float64", case, True))
        for model in self.models:
            for integrator in model.integrators(self.integrators):
                for dt in self.dts:
                    for dtype in self.dtypes:
                        for case in CASES:
                            out.append(self._task(model, integrator, dt, dtype, case, False))
        return out

    def _task(
        self, model: Model, integrator: str, dt: float, dtype: str, case: str, reference: bool
    ) -> dict[str, Any]:
        kind = "reference" if reference else "case"
        return {
            "key": f"compare-{kind}-{model.name}-{integrator}-{dt!r}-{dtype}-{case}",
            "model": model.name,
            "integrator": integrator,
            "dt": dt,
            "dtype": dtype,
            "case": case,
            "tables": model.tables(integrator, dtype),
            "size": self.size,
            "reference": reference,
        }


def run_task(task: dict[str, Any]) -> dict[str, Any]:
    """A worker's part: run ``task``'s case and return its result (``cases``)."""
    return CASES[task["case"]](task["tables"], task["dt"], task["size"])
