"""The task bodies, run in a fresh process against a real database (no broker needed for .run())."""

import os
import pickle
import subprocess
import time
import sys
from pathlib import Path

from datetime import timedelta

import numpy as np
import pytest
from sqlalchemy import update
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import upgrade
from backend.app.jobs import protocol
from backend.app.jobs.optimisation import Optimisation
from backend.app.jobs.optimisation import store as study
from backend.app.jobs.simulation import Simulation
from backend.app.models import utcnow
from wheelchair.front import Front
from wheelchair.optimise import Checkpointer
from wheelchair.scenarios import Scenario
from wheelchair.study import StudySpec, run_study

REPO = Path(__file__).resolve().parents[2]
SPEC = StudySpec(
    variables={"K_s": (10000.0, 20000.0), "N_s": (1000.0, 2500.0)},
    scenarios=[Scenario(kind="random", duration=1.0)],
    pop_size=12,
    n_gen=6,
    seed=3,
)


@pytest.fixture
def db(tmp_path):
    url = f"sqlite:///{tmp_path / 'w.db'}"
    upgrade(url)
    engine = create_db_engine(url)
    yield url, sessionmaker(bind=engine, expire_on_commit=False)
    engine.dispose()


def run_task(url: str, task: str, job_id: str, tmp: Path, log: list[str] | None = None) -> str:
    """Run one task in a fresh process; what it returned (its log appended to `log`)."""
    env = dict(os.environ, DATABASE_URL=url, EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp / 'b.db'}", PYTHONPATH=str(REPO))
    env.pop("REDIS_URL", None)
    code = f"from worker.tasks import TASKS; print(TASKS[{task!r}].run({job_id!r}))"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    if log is not None:
        log.append(out.stderr)
    return out.stdout.strip()


def _told_without_internals(error: str) -> None:
    """A client's failure reason carries no traceback and no server path."""
    assert "Traceback" not in error and 'File "' not in error and str(REPO) not in error and ".py" not in error, error


def test_a_failure_is_recorded_with_its_reason(db, tmp_path):
    url, sessions = db
    bad = SPEC.to_dict() | {"variables": {"K_s": [20000.0, 10000.0]}}
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=bad, n_gen=6, name=None)
    log: list[str] = []
    assert run_task(url, "optimisation", job.id, tmp_path, log) == "failed"
    with sessions() as s:
        job = crud.get_job(s, Optimisation, job.id)
        assert job.status == "failed" and job.error.startswith("variables.K_s: ") and "lower bound" in job.error
    _told_without_internals(job.error)
    assert "Traceback" in log[0] and "worker/job.py" in log[0]  # the whole story is in the worker's log


def test_a_simulation_without_equilibrium_fails_naming_its_parameter(db, tmp_path):
    """A request stored before the science judged equilibria at submission (the API now refuses it with a 422)."""
    url, sessions = db
    with sessions() as s:
        sim = crud.create_job(s, Simulation, request={"scenario": {"kind": "step", "duration": 0.5},
                                                      "overrides": {"r0_f": 1.8}})
    log: list[str] = []
    assert run_task(url, "simulation", sim.id, tmp_path, log) == "failed"
    with sessions() as s:
        error = crud.get_job(s, Simulation, sim.id).error
    assert error.startswith("overrides.r0_f: r0_f = 1.8: no static equilibrium"), error
    _told_without_internals(error)
    assert "Traceback" in log[0]


def test_a_redelivered_job_resumes_from_its_checkpoint(db, tmp_path):
    url, sessions = db
    states: list[bytes] = []
    full = Front.of_study(run_study(SPEC, [Checkpointer(states.append)])).model_dump(mode="json")
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=SPEC.to_dict(), n_gen=SPEC.n_gen, name=None)
        protocol.claim(s, Optimisation, job.id, stale_after=60.0, max_attempts=5)  # the first delivery: it got to generation 3, then died
        study.save_checkpoint(s, job.id, states[2])
    # while its heartbeat is fresh the job is someone else's: a duplicate message does nothing
    assert run_task(url, "optimisation", job.id, tmp_path) == "skipped"
    with sessions() as s:  # an hour later the heartbeat is stale
        s.execute(update(Optimisation).values(heartbeat_at=utcnow() - timedelta(hours=1)))
        s.commit()
    assert run_task(url, "optimisation", job.id, tmp_path) == "done"
    with sessions() as s:
        job = crud.get_job(s, Optimisation, job.id)
        assert job.status == "succeeded" and job.attempts == 2
        assert [p.generation for p in study.list_progress(s, job.id)] == [4, 5, 6]
        F = np.array([row.f for row in study.list_solutions(s, job.id)])
    np.testing.assert_allclose(F, np.asarray(full["F"]), rtol=1e-9)
    assert run_task(url, "optimisation", job.id, tmp_path) == "skipped"  # a late duplicate


class Trap:
    """A pickle that creates a file when it is loaded: what a hostile checkpoint row could hold."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return Path.touch, (self.marker,)


def test_a_pickled_checkpoint_fails_the_job_and_runs_no_code_on_the_worker(db, tmp_path):
    url, sessions = db
    marker = tmp_path / "pickle-ran"
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=SPEC.to_dict(), n_gen=SPEC.n_gen, name=None)
        study.save_checkpoint(s, job.id, pickle.dumps(Trap(marker)))
    assert run_task(url, "optimisation", job.id, tmp_path) == "failed"
    with sessions() as s:
        job = crud.get_job(s, Optimisation, job.id)
        assert job.status == "failed" and "not a checkpoint of this optimiser" in job.error
    assert not marker.exists()


def test_simulation_task_stores_summary_and_histories(db, tmp_path):
    url, sessions = db
    with sessions() as s:
        request = {"scenario": {"kind": "step", "duration": 1.0}, "overrides": {}, "user_mass": True}
        sim = crud.create_job(s, Simulation, request=request)
    assert run_task(url, "simulation", sim.id, tmp_path) == "done"
    with sessions() as s:
        sim = crud.get_job(s, Simulation, sim.id)
        assert sim.status == "succeeded"
        assert sim.summary["parameters"]["m_s"] > 100  # user mass added
        assert len(sim.histories["t"]) == len(sim.histories["zdd"]) > 10


def test_a_runner_that_lost_its_claim_stops_and_writes_nothing_more(db, tmp_path):
    """A frozen worker's job was requeued and claimed by another: the old runner stops at its next generation."""
    url, sessions = db
    long = StudySpec.from_dict(SPEC.to_dict() | {"n_gen": 2000})
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=long.to_dict(), n_gen=long.n_gen, name=None)
    env = dict(os.environ, DATABASE_URL=url, EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp_path / 'b.db'}", PYTHONPATH=str(REPO))
    env.pop("REDIS_URL", None)
    code = "from worker.tasks import TASKS; print(TASKS['optimisation'].run(%r))" % job.id
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, env=env, stdout=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while True:
            with sessions() as s:
                generation = crud.get_job(s, Optimisation, job.id).generation
            if generation >= 3:
                break
            assert proc.poll() is None, f"the runner exited before generation 3: {proc.communicate()[0]}"
            assert time.monotonic() < deadline, f"the runner reached generation {generation} of 3 in 120 s"
            time.sleep(0.05)
        with sessions() as s:  # another worker takes the job over (claim 2)
            s.execute(update(Optimisation).where(Optimisation.id == job.id).values(attempts=2))
            s.commit()
            taken_at = crud.get_job(s, Optimisation, job.id).generation
        out, _ = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert out.strip() == "superseded"
    with sessions() as s:
        job = crud.get_job(s, Optimisation, job.id)
        assert job.status == "running" and job.attempts == 2 and job.generation <= taken_at + 1
        assert len(study.list_progress(s, job.id)) <= taken_at + 1
