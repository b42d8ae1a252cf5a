"""Job kinds and the one mechanism that serves them all (registry, protocol, generic routes).

Importing this package registers every kind: add a new kind's module to the import below.
"""

from backend.app.jobs import evaluation, optimisation, simulation  # noqa: F401 (each registers its kind)
from backend.app.jobs.registry import KINDS, JobKind, JobRun, register
from backend.app.models import Base

__all__ = ["KINDS", "Base", "JobKind", "JobRun", "register"]
