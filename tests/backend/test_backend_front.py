"""A scenario-set study's front through the database (both): constraints, feasibility and per-scenario metrics."""

import csv
import io

import numpy as np
import pytest
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import upgrade
from backend.app.jobs import protocol
from backend.app.jobs.optimisation import Optimisation
from backend.app.jobs.optimisation.routes import build_front
from backend.app.jobs.optimisation.store import store_result
from wheelchair.front import Front, front_csv
from wheelchair.study import StudySpec, run_study

SPEC = StudySpec.model_validate({
    "variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]},
    "scenarios": [{"name": "empty", "kind": "step", "duration": 0.6},
                  {"name": "laden", "kind": "step", "duration": 0.6, "user_mass_kg": 80}],
    "objectives": ["f1:mean", "f2:max"],
    "constraints": ["f1:max<=4", "f3:mean>=0.001"],
    "pop_size": 8, "n_gen": 3,
})


@pytest.fixture(scope="module")
def result():
    return Front.of_study(run_study(SPEC)).model_dump(mode="json")


def test_the_front_keeps_every_scenario_metric_and_constraint(db_url, result):
    upgrade(db_url)
    sessions = sessionmaker(bind=create_db_engine(db_url), expire_on_commit=False)
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=SPEC.to_dict(), n_gen=SPEC.n_gen, name=None)
        protocol.claim(s, Optimisation, job.id, stale_after=60.0, max_attempts=5)
        assert protocol.finish(s, Optimisation, job.id, Front.model_validate(result), store_result, job.attempts)
    with sessions() as s:
        front = build_front(s, crud.get_job(s, Optimisation, job.id))
    n = len(result["X"])
    assert n > 0 and front.X == result["X"] and front.F == result["F"]
    assert front.G == result["G"] and front.feasible == result["feasible"] and front.feasible_found
    assert [c.metric for c in front.constraints] == ["f1", "f3"] and front.aggregates == ["mean", "max"]
    assert [sc.name for sc in front.scenarios] == ["empty", "laden"]
    assert front.model_dump(exclude={"id", "status", "final"}) == Front.model_validate(result).model_dump()  # as run
    assert set(front.metrics) == {"empty", "laden"}
    for scenario in ("empty", "laden"):
        assert front.metrics[scenario]["f1"] == pytest.approx(result["metrics"][scenario]["f1"])
        assert len(front.metrics[scenario]["f2"]) == n
    # F is each objective's aggregate of the per-scenario metrics; G each constraint's margin
    f1 = np.array([front.metrics[s]["f1"] for s in ("empty", "laden")])
    np.testing.assert_allclose(np.array(front.F)[:, 0], f1.mean(axis=0))
    np.testing.assert_allclose(np.array(front.G)[:, 0], f1.max(axis=0) - 4)
    assert all(front.feasible) == bool(np.all(np.array(front.G) <= 0))

    rows = list(csv.reader(io.StringIO(front_csv(front))))
    header = rows[0]
    assert {"G f1:max<=4 [m/s^2]", "G f3:mean>=0.001 [m]", "feasible", "f1 @ empty [m/s^2]", "f1 @ laden [m/s^2]",
            "travel_rms @ laden [m]"} <= set(header)
    assert len(rows) == n + 2
    first, nominal = dict(zip(header, rows[1])), dict(zip(header, rows[-1]))
    assert float(first["f1 @ laden [m/s^2]"]) == front.metrics["laden"]["f1"][0]  # repr: the same float
    assert nominal["index"] == "nominal" and float(nominal["f1 @ laden [m/s^2]"]) == front.nominal.metrics["laden"]["f1"]
    assert float(nominal["G f1:max<=4 [m/s^2]"]) == front.nominal.G[0] and nominal["compromise"] == "0"
