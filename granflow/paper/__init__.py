"""``granflow reproduce``: the paper's scenes run as seed ensembles on the sweep engine
(``runs``), each of its claims checked against them (``claims``, ``variants``) by one rule
(``verdict``), and written as a table, numbers and figures (``results``).

Every claim is measured by running scenes (never assumed) and analysed from their records;
the outcome is a table, the numbers and the figures. ``--quick`` runs every ensemble briefly
to check that the pipeline works (its numbers mean nothing).
"""

from __future__ import annotations

from .claims import claims
from .results import write_report
from .runs import ENSEMBLES, STUDIES, Ensemble, Reproduction, RunResult, labels, run_all

__all__ = [
    "ENSEMBLES",
    "STUDIES",
    "Ensemble",
    "Reproduction",
    "RunResult",
    "claims",
    "labels",
    "run_all",
    "write_report",
]
