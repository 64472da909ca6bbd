"""The built-in recorders, a plugin apart from the physics: named by reference, so that a
process that never records imports neither mcap nor rerun, and a recorder that cannot be
imported takes nothing else with it."""

from granflow import hookimpl

RECORDERS = {
    "mcap": "granflow_builtins.record_mcap:McapRecorder",
    "rerun": "granflow_builtins.record_rerun:RerunRecorder",
}


@hookimpl
def granflow_observers() -> dict[str, str]:
    return RECORDERS


@hookimpl
def granflow_recorders() -> dict[str, str]:
    return RECORDERS
