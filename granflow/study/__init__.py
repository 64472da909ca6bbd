"""Studies: parameter sweeps and seed ensembles of scenes, run on Dask.

Import ``granflow.study`` (or call ``granflow.sweep``) only where a study runs: it brings in
Dask and pyarrow (the ``sweep`` extra), which ``import granflow`` does not.
"""

from .engine import local_client, sweep, sweep_many
from .plan import plan, run_key
from .spec import Spec, builtin_study_names, load_spec

__all__ = [
    "Spec",
    "builtin_study_names",
    "load_spec",
    "local_client",
    "plan",
    "run_key",
    "sweep",
    "sweep_many",
]
