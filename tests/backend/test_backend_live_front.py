"""A running study's front marks its infeasible designs too (both databases): live_front keeps `feasible`."""

from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import upgrade
from backend.app.jobs.optimisation import Optimisation
from backend.app.jobs.optimisation.routes import build_front
from backend.app.jobs.optimisation.store import record_generations
from wheelchair.study import StudySpec

SPEC = StudySpec.model_validate({"variables": {"K_s": [10_000, 20_000]}, "objectives": ["f1", "f2"],
                                 "constraints": ["f1:max<=2"], "pop_size": 4, "n_gen": 3})


def test_the_live_front_says_which_designs_are_feasible(db_url):
    upgrade(db_url)
    sessions = sessionmaker(bind=create_db_engine(db_url), expire_on_commit=False)
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=SPEC.to_dict(), n_gen=3, name=None)
        row = dict(generation=1, n_gen=3, n_eval=4, elapsed=0.1, eta=0.2, hypervolume=0.0, n_front=2)
        assert record_generations(s, job.id, [row], X=[[11_000.0], [12_000.0]], F=[[1.9, 300.0], [2.1, 250.0]],
                                  feasible=[True, False])
    with sessions() as s:
        front = build_front(s, crud.get_job(s, Optimisation, job.id))
    assert not front.final and front.feasible == [True, False]
    assert [str(c) for c in front.constraints] == ["f1:max<=2"] and front.objectives == ["f1", "f2"]

