"""``granflow reproduce``: the paper's scenes run (``runs``) and each of its claims checked
against them (``claims``).

Every claim is measured by running scenes (never assumed) and analysed from their records;
the outcome is a table, the numbers and the figures. ``--quick`` runs every scene briefly to
check that the pipeline works (its numbers mean nothing).
"""

from .claims import claims, write_report
from .runs import RUNS, RunResult, RunSpec, run_all, run_one

__all__ = ["RUNS", "RunResult", "RunSpec", "claims", "run_all", "run_one", "write_report"]
