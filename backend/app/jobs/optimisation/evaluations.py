"""One study over many workers (issue 21): each generation's designs in chunks on the `evaluations` queue.

The study's worker sends a generation as EVALUATION_CHUNKS tasks (EVALUATE_TASK) and gathers their
F and G in order; the evaluation workers (`-Q evaluations`, nothing else) run `evaluate_chunk`. A
design's F and G do not depend on its batch (wheelchair/batch.py), so the front is the same bits for
any number of chunks and workers, and the same as the CLI's.

A worker killed mid-chunk loses nothing: Celery hands the chunk to another worker when a pool process
dies (acks_late, reject_on_worker_lost), and a chunk without an answer after EVALUATION_TIMEOUT s (its
whole worker vanished and the broker holds its message until the visibility timeout, or no evaluation
worker runs) is evaluated by the study's own worker. One answer per chunk is read, so every design is
counted once.
"""

import base64
import functools
import logging
import time
from dataclasses import dataclass, field

import numpy as np
from celery import Celery
from celery.exceptions import TimeoutError as ResultTimeout

from backend.app.core.config import Settings
from wheelchair.study import StudyProblem, StudySpec

logger = logging.getLogger(__name__)
EVALUATE_TASK = "wheelchair.evaluate_chunk"  # one chunk of a generation's designs: evaluate_chunk


def evaluation_queue(settings: Settings) -> str:
    """The queue of EVALUATE_TASK: served by evaluation workers only (`-Q evaluations`), never by a study's."""
    return f"{settings.QUEUE_PREFIX}evaluations"


def pack(array: np.ndarray) -> dict:
    """An array as JSON: its float64 bytes in base64 (exact, NaN included) and its shape."""
    array = np.ascontiguousarray(array, dtype="<f8")
    return {"shape": list(array.shape), "data": base64.b64encode(array.tobytes()).decode("ascii")}


def unpack(packed: dict) -> np.ndarray:
    return np.frombuffer(base64.b64decode(packed["data"]), "<f8").reshape(packed["shape"]).copy()


@functools.lru_cache(maxsize=4)
def _problem(spec: str) -> StudyProblem:
    """A worker builds a study's road tables once, not once per chunk."""
    return StudyProblem(StudySpec.model_validate_json(spec))


def evaluate_chunk(spec: str, X: dict) -> dict:
    """The evaluation worker's task: F and G of designs X of study `spec` (JSON), and its seconds."""
    started = time.perf_counter()
    F, G = _problem(spec).evaluate(unpack(X))
    return {"F": pack(F), "G": pack(G), "seconds": time.perf_counter() - started}


@dataclass
class GenerationTimes:
    """One generation's evaluation: its wall time and the seconds each chunk computed in its worker."""

    wall: float
    chunks: list[float]

    @property
    def overhead(self) -> float:
        """Dispatch, transfer and gather: the wall time beyond the slowest chunk."""
        return self.wall - max(self.chunks, default=0.0)


@dataclass
class ChunkedEvaluation:
    """`evaluate(X)` -> (F, G) of a study, over the evaluation workers; `times` of every generation."""

    app: Celery
    settings: Settings
    spec: str
    times: list[GenerationTimes] = field(default_factory=list)

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        started = time.perf_counter()
        parts = np.array_split(X, min(self.settings.EVALUATION_CHUNKS, len(X)))
        sent = [self._send(part) for part in parts]  # all out first: the workers take them at once
        answers = [self._gather(result, part) for result, part in zip(sent, parts)]
        self.times.append(GenerationTimes(time.perf_counter() - started, [a["seconds"] for a in answers]))
        return (np.vstack([unpack(a["F"]) for a in answers]), np.vstack([unpack(a["G"]) for a in answers]))

    def _send(self, part: np.ndarray):
        return self.app.send_task(EVALUATE_TASK, args=[self.spec, pack(part)], queue=evaluation_queue(self.settings))

    def _gather(self, result, part: np.ndarray) -> dict:
        """The chunk's answer, or after EVALUATION_TIMEOUT s without one the chunk evaluated here."""
        try:
            answer = result.get(timeout=self.settings.EVALUATION_TIMEOUT, interval=0.005, disable_sync_subtasks=False)
        except ResultTimeout:
            logger.warning("chunk %s: no answer in %g s, evaluated by the study's worker", result.id,
                           self.settings.EVALUATION_TIMEOUT)
            return evaluate_chunk(self.spec, pack(part))
        result.forget()
        return answer
