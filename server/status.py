"""The life cycle of runs and experiments, shared by the database, the executor and the API."""

from __future__ import annotations

from collections.abc import Iterable
from enum import StrEnum


class Status(StrEnum):
    queued = "queued"
    running = "running"
    done = "done"
    failed = "failed"
    cancelled = "cancelled"


TERMINAL = frozenset({Status.done, Status.failed, Status.cancelled})


def experiment_status(cancel_requested: bool, run_statuses: Iterable[str]) -> Status:
    """An experiment's status from its runs'.

    A cancel is final at once (the user's intent), even while its workers take a moment to stop; otherwise the
    experiment is done when every run is, failed when every run has finished and one failed, queued while no run
    has started, running in between.
    """
    if cancel_requested:
        return Status.cancelled
    statuses = set(run_statuses)
    if not statuses or statuses == {Status.queued}:
        return Status.queued
    if statuses <= TERMINAL:
        return Status.done if statuses == {Status.done} else Status.failed
    return Status.running
