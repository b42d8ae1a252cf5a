"""A running job's lease: a thread refreshes heartbeat_at while the task works, and notices a lost claim."""

import logging
import threading

from sqlalchemy.orm import Session, sessionmaker

from backend.app.jobs import protocol
from backend.app.models import JobMixin

logger = logging.getLogger(__name__)


class Lease:
    """`with Lease(...)`: heartbeat of claim `attempt` every `interval` s until the block ends.

    `lost` is set once the claim is gone (the job was requeued, reclaimed or deleted); the
    task's own writes are conditional on the claim as well, so `lost` is only a hint.
    """

    def __init__(self, sessions: sessionmaker[Session], table: type[JobMixin], job_id: str, attempt: int,
                 interval: float):
        self.sessions, self.table, self.job_id, self.attempt, self.interval = sessions, table, job_id, attempt, interval
        self.lost = threading.Event()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._beat, name=f"lease-{job_id}", daemon=True)

    def _beat(self) -> None:
        while not self._done.wait(self.interval):
            try:
                with self.sessions() as session:
                    held = protocol.heartbeat(session, self.table, self.job_id, self.attempt)
            except Exception:  # a database hiccup: try again at the next beat
                logger.exception("heartbeat of %s failed", self.job_id)
                continue
            if not held:
                logger.warning("%s %s: claim %d lost", self.table.__name__, self.job_id, self.attempt)
                self.lost.set()
                return

    def __enter__(self) -> "Lease":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._done.set()
        self._thread.join()
