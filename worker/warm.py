"""Warm the numerical kernels in a worker process before it takes a task (issue 12, item 4).

Without this a new worker's first study spends its first generation loading (or, with no
numba cache yet, compiling) the batched kernel, and its first simulation the accurate
simulator's right-hand side, so a new study shows no progress at first. Celery's
worker_process_init (worker/celery_app.py) calls warm_up in every pool process (and in a solo
worker) before it takes a task.
"""

import logging
import time

import numpy as np

from wheelchair import batch
from wheelchair.scenarios import RandomRoadScenario, StepScenario
from wheelchair.simulate import SimulationRequest
from wheelchair.study import StudyProblem, StudySpec

logger = logging.getLogger(__name__)


def warm_batch() -> None:
    """The study's path: batch.warm_up where the science provides one, else two designs of a short study."""
    warm = getattr(batch, "warm_up", None)
    if callable(warm):
        warm()
        return
    spec = StudySpec(scenarios=[RandomRoadScenario(duration=0.1)])
    lower, upper = (np.array(bound) for bound in zip(*spec.variables.values()))
    StudyProblem(spec)(np.array([lower + 0.25 * (upper - lower), lower + 0.75 * (upper - lower)]))


def warm_simulator() -> None:
    """The simulation's path: a 10 ms accurate run (right-hand side, road, equilibrium, metrics)."""
    SimulationRequest(scenario=StepScenario(duration=0.01)).run()


def warm_up() -> float:
    """Warm both paths; the seconds it took (logged)."""
    started = time.perf_counter()
    warm_batch()
    warm_simulator()
    seconds = time.perf_counter() - started
    logger.info("kernels warm in %.1f s (batched evaluator and accurate simulator)", seconds)
    return seconds
