"""Recorders: the observers that write a run's record. What a recorder may be told from
outside its scene table, by the run driver before the run starts, it declares by its type:
every ``Recorder`` hears which recorded run a resumed one continues, and a ``LiveRecorder``
can also send the run to a live viewer."""

from __future__ import annotations

from abc import ABC, abstractmethod

from ..interfaces import Observer


class Recorder(Observer):
    """An observer that writes the run's record (the ``granflow_recorders`` hook lists the
    installed ones, and ``granflow run`` adds them to a scene unless ``--no-record``)."""

    def continues(self, parent_run_id: str) -> None:
        """This run continues the recorded run ``parent_run_id`` (``granflow run --resume``);
        told before the run starts. A recorder that keeps a run's lineage notes it; this one
        keeps nothing."""


class LiveRecorder(Recorder, ABC):
    """A recorder that can also stream the run to a live viewer while it records."""

    @abstractmethod
    def stream(self, url: str) -> None:
        """Send the run to the viewer at ``url`` as well, from its start (``granflow run
        --view``); told before the run starts."""
