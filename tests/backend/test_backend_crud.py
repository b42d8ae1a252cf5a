"""Persistence on both databases: progress is unique per generation, results land in rows, delete cascades."""

import numpy as np
from sqlalchemy import func, select
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import upgrade
from backend.app.jobs import protocol
from backend.app.jobs.optimisation import Optimisation, OptimisationProgress, ParetoSolution
from backend.app.jobs.optimisation import store as study
from backend.app.jobs.simulation import Simulation
from wheelchair.front import Front


def _sessions(db_url):
    upgrade(db_url)
    return sessionmaker(bind=create_db_engine(db_url), expire_on_commit=False)


def _claim(s, table, job_id):
    return protocol.claim(s, table, job_id, stale_after=60.0, max_attempts=5)


def _count(s, table) -> int:
    return s.scalar(select(func.count()).select_from(table))


def test_progress_is_stored_once_per_generation(db_url):
    sessions = _sessions(db_url)
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec={"n_gen": 5}, n_gen=5, name=None)
        assert _claim(s, Optimisation, job.id) is not None
        X, F = np.array([[1.0, 2.0]]), np.array([[np.float64(0.5), np.nan]])
        for _ in range(2):  # a redelivered task reports generation 1 again
            study.record_progress(s, job.id, generation=1, n_gen=5, n_eval=24, elapsed=1.0, eta=4.0,
                                  hypervolume=np.float64(0.3), X=X, F=F, checkpoint=b"gen1")
        study.record_progress(s, job.id, generation=2, n_gen=5, n_eval=36, elapsed=2.0, eta=float("inf"),
                              hypervolume=float("nan"))
        assert _count(s, OptimisationProgress) == 2
        rows = study.list_progress(s, job.id)
        assert [r.generation for r in rows] == [1, 2]
        assert rows[1].eta is None and rows[1].hypervolume is None
        s.expire_all()
        job = crud.get_job(s, Optimisation, job.id)
        assert job.generation == 2 and job.n_eval == 36 and job.checkpoint_generation == 1 and job.checkpoint == b"gen1"
        assert job.attempts == 1 and job.status == "running"


def test_result_and_front_rows(db_url, tiny_study, tiny_front):
    sessions = _sessions(db_url)
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=tiny_study.to_dict(), n_gen=1, name="x")
        _claim(s, Optimisation, job.id)
        study.save_checkpoint(s, job.id, b"\x00state")
        assert study.load_checkpoint(s, job.id) == b"\x00state"
        assert protocol.finish(s, Optimisation, job.id, tiny_front, study.store_result)
        s.expire_all()
        job = crud.get_job(s, Optimisation, job.id)
        assert job.status == "succeeded" and not Front.DESIGN_COLUMNS & set(job.result)
        assert job.result["hypervolume"] == tiny_front.hypervolume and job.stop_reason == "n_gen"
        rows = study.list_solutions(s, job.id)
        assert [(r.x, r.f, r.g, r.feasible) for r in rows] == list(zip(tiny_front.X, tiny_front.F, tiny_front.G,
                                                                      tiny_front.feasible))
        assert [r.metrics["step"]["f1"] for r in rows] == tiny_front.metrics["step"]["f1"]
        assert study.stored_front(s, job) == tiny_front  # the front reads back as it was stored
        assert _claim(s, Optimisation, job.id) is None  # a late redelivery does nothing


def test_stopped_on_request_is_cancelled_and_failure_keeps_reason(db_url, tiny_front):
    sessions = _sessions(db_url)
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec={}, n_gen=3, name=None)
        _claim(s, Optimisation, job.id)
        study.record_progress(s, job.id, generation=1, n_gen=3, n_eval=12, elapsed=0.1, eta=0.2, hypervolume=0.5)
        assert not protocol.should_stop(s, Optimisation, job.id)
        protocol.request_cancel(s, crud.get_job(s, Optimisation, job.id))
        assert protocol.should_stop(s, Optimisation, job.id)
        stopped = tiny_front.model_copy(update={"stopped": True, "termination_reason": "cancelled"})
        protocol.finish(s, Optimisation, job.id, stopped, study.store_result)
        assert crud.get_job(s, Optimisation, job.id).status == "cancelled"
        crud.delete_job(s, crud.get_job(s, Optimisation, job.id))  # its progress and front go with it
        assert _count(s, OptimisationProgress) == 0 and _count(s, ParetoSolution) == 0

        other = crud.create_job(s, Optimisation, spec={}, n_gen=3, name=None)
        protocol.fail(s, Optimisation, other.id, "ValueError: boom")
        s.expire_all()
        other = crud.get_job(s, Optimisation, other.id)
        assert other.status == "failed" and other.error == "ValueError: boom" and other.finished_at is not None
        crud.delete_job(s, other)
        assert protocol.should_stop(s, Optimisation, other.id)  # gone: a running worker stops


def test_pages_are_per_owner_and_status(db_url):
    sessions = _sessions(db_url)
    with sessions() as s:
        mine = [crud.create_job(s, Simulation, owner="me", request={"n": i}) for i in range(3)]
        crud.create_job(s, Simulation, owner="you", request={})
        protocol.request_cancel(s, mine[0])
        rows, count = crud.list_jobs(s, Simulation, owner="me", skip=1, limit=1)
        assert count == 3 and [r.id for r in rows] == [mine[1].id]  # newest first
        assert [r.id for r in crud.list_jobs(s, Simulation, owner="me", status="cancelled")[0]] == [mine[0].id]
        assert crud.count_active(s, Simulation, "me") == 2
        assert crud.get_job(s, Simulation, mine[1].id, owner="you") is None
        assert crud.get_job(s, Simulation, mine[1].id, owner="me").request == {"n": 1}


def test_to_jsonable_converts_arrays_whole_with_non_finite_values_as_null():
    """The live front's arrays go in one call (issue 12 item 5), with the values the element-wise path gave."""
    F = np.array([[1.5, np.nan], [-np.inf, 2.0]])
    out = crud.to_jsonable({"F": F, "n": np.arange(2), "ok": np.array([True, False]), "empty": np.zeros((0, 3))})
    assert out == {"F": [[1.5, None], [None, 2.0]], "n": [0, 1], "ok": [True, False], "empty": []}
    assert all(type(v) is float for v in out["F"][0][:1] + out["F"][1][1:])
    assert crud.to_jsonable(np.float64(np.inf)) is None
