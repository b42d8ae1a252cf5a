"""Retrying a unit of database work through transient errors: a dropped connection, a restart, a serialisation failure.

A worker's write (a study's progress batch, its result, a heartbeat) is one transaction in a fresh
session, so it can simply be run again: the writes are conditional on the claim and idempotent (a
progress row written twice is the same row). A connection terminated by pg_terminate_backend, or a
PostgreSQL restart, failed a study for good before (issue 22).
"""

import logging
import time
from collections.abc import Callable
from typing import TypeVar

from backend.app.core.errors import is_transient

logger = logging.getLogger(__name__)

T = TypeVar("T")

RETRY_FOR_S = 60.0  # how long a unit is tried again: longer than a database restart
FIRST_PAUSE_S, LONGEST_PAUSE_S = 0.1, 2.0


class DatabaseUnavailable(RuntimeError):
    """The database stayed unreachable for RETRY_FOR_S: leave the job to the recovery sweep (it is requeued)."""


def retrying(unit: Callable[[], T], what: str, retry_for: float = RETRY_FOR_S) -> T:
    """unit(), run again after a transient database error (pauses doubling up to LONGEST_PAUSE_S) for up to
    `retry_for` s; DatabaseUnavailable after that. Any other error is raised at once."""
    deadline, pause = time.monotonic() + retry_for, FIRST_PAUSE_S
    while True:
        try:
            return unit()
        except Exception as exc:
            if not is_transient(exc):
                raise
            if time.monotonic() + pause > deadline:
                raise DatabaseUnavailable(f"{what}: the database stayed unavailable for {retry_for:g} s") from exc
            logger.warning("%s: transient database error (%s), again in %.1f s", what, type(exc).__name__, pause)
            time.sleep(pause)
            pause = min(2 * pause, LONGEST_PAUSE_S)
