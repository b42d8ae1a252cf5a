"""Migration 0007 on both databases: studies of every older shape, stored at revision 0006, read in the
current shape afterwards (StudySpec, Front), their numbers unchanged to the bit; a current study unchanged."""

import pytest
import sqlalchemy as sa
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import upgrade
from backend.app.jobs import protocol
from backend.app.jobs.optimisation import Optimisation, ParetoSolution
from backend.app.jobs.optimisation.routes import build_front
from backend.app.jobs.optimisation.store import store_result, stored_front
from backend.app.jobs.simulation import Simulation
from wheelchair.front import FrontScenario, front_csv
from wheelchair.presets import PAPER
from wheelchair.scenarios import KINDS
from wheelchair.simulate import SimulationRequest
from wheelchair.study import StudySpec

# The spec of a study stored before scenario sets (StudySpec.to_dict of the dataclass, issue 7): one scenario
# of the fields it had then, objectives as names.
OLD_SCENARIO = {"kind": "random", "road_class": None, "phi0": None, "speed_kmh": 8.0, "duration": None, "road_seed": 0,
                "n_sines": 200, "bump_start": 1.0, "bump_length": 0.5, "bump_height": 0.02}
OLD_GA = {"crossover_prob": None, "crossover_eta": None, "mutation_prob": None, "mutation_eta": None, "ftol": 1e-4}
OLD_SPEC = {"variables": {"K_s": [10000.0, 20000.0], "N_s": [1000.0, 2500.0]}, "objectives": ["f2", "f1", "f3"],
            "scenario": OLD_SCENARIO, "user_mass": True, "pop_size": 8, "n_gen": 3, "seed": 1,
            "termination": "n_gen", **OLD_GA}
OLD_PAPER = {"variables": {name: list(bounds) for name, bounds in PAPER.variables.items()},
             "objectives": ["f1", "f2", "f3"], "scenario": OLD_SCENARIO, "user_mass": False, "pop_size": 250,
             "n_gen": 400, "seed": 1, "termination": "n_gen", **OLD_GA | {"ftol": PAPER.ftol}}
X = [[12345.678901234567, 1234.5678901234567], [19999.999999999996, 1000.0000000000001]]
F = [[301.23456789012345, 1.2345678901234567, 0.012345678901234567], [250.0, 2.5, 0.0125]]
NORMS = {"1": [1.0, 2.0], "2": [0.7, 1.4], "inf": [0.5, 1.0], "f1f2": [0.1, 0.2], "f2f3": [0.3, 0.4], "f1f3": [0.5, 0.6]}
DESIGN = {"index": 0, "x": {"K_s": X[0][0], "N_s": X[0][1]}, "f": {"f2": F[0][0], "f1": F[0][1], "f3": F[0][2]}}
# its result: pair norms named by column ("f1f2": the first two objectives, here f2 and f1)
OLD_RESULT = {"variables": ["K_s", "N_s"], "objectives": ["f2", "f1", "f3"], "hypervolume": [0.5, 0.75],
              "ref_point": [330.0, 2.75, 0.0138], "n_gen": 3, "n_eval": 24, "stopped": False, "norms": NORMS,
              "norm": "2", "compromise": DESIGN, "best": {"f2": DESIGN, "f1": DESIGN, "f3": DESIGN}, "knees": [],
              "table": {"norm": "2", "variables": ["K_s", "N_s"], "objectives": ["f2", "f1", "f3"],
                        "rows": [DESIGN | {"label": "compromise"}]}}

# A scenario-set study of before issue 11 (no nominal, no termination_reason; scenarios without the step's
# and the rig bump's geometry), cancelled; its rows have G, feasible and metrics.
SET_SCENARIOS = [{"name": None, "kind": "step", "road_class": None, "phi0": None, "speed_kmh": 8.0, "duration": 0.6,
                  "road_seed": 0, "n_sines": 200, "bump_start": 1.0, "bump_length": 0.5, "bump_height": 0.02,
                  "curb_start": 1.0, "curb_height": 0.05, "user_mass_kg": 80.0}]
SET_SCENARIOS += [SET_SCENARIOS[0] | {"user_mass_kg": 0.0}]
SET_SPEC = {"variables": {"K_s": [10000.0, 20000.0]}, "objectives": [{"metric": "f1", "aggregate": "mean"},
            {"metric": "f2", "aggregate": "max"}], "constraints": [{"metric": "f3", "aggregate": "max", "op": "<=",
            "limit": 0.05}], "scenarios": SET_SCENARIOS, "user_mass": False, "pop_size": 8, "n_gen": 5, "seed": 2,
            "termination": "n_gen", **OLD_GA}
SET_RESULT = {"variables": ["K_s"], "objectives": ["f1", "f2"], "aggregates": ["mean", "max"],
              "scenarios": [SET_SCENARIOS[0] | {"run_time": 0.6, "name": "step, 80 kg", "mass_on_board_kg": 80.0},
                            SET_SCENARIOS[1] | {"run_time": 0.6, "name": "step", "mass_on_board_kg": 0.0}],
              "constraints": SET_SPEC["constraints"], "feasible_found": True, "hypervolume": [0.25],
              "ref_point": [2.0, 300.0], "n_gen": 1, "n_eval": 8, "stopped": True,
              "norms": {"1": [0.0], "2": [0.0], "inf": [0.0], "f1f2": [0.0]}, "norm": "2",
              "compromise": {"index": 0, "x": {"K_s": 15000.5}, "f": {"f1": 1.5, "f2": 280.25}},
              "best": {"f1": {"index": 0, "x": {"K_s": 15000.5}, "f": {"f1": 1.5, "f2": 280.25}}}, "knees": [0],
              "table": None}
SET_ROW = {"x": [15000.5], "f": [1.5, 280.25], "g": [-0.01], "feasible": True,
           "metrics": {"step, 80 kg": {"f1": 1.5, "f2": 280.25, "f3": 0.04}, "step": {"f1": 1.5, "f2": 260.0, "f3": 0.045}}}

pareto = sa.table("pareto_solutions", sa.column("optimisation_id"), sa.column("position"), sa.column("x", sa.JSON),
                  sa.column("f", sa.JSON), sa.column("g", sa.JSON), sa.column("feasible"), sa.column("metrics", sa.JSON))


def _study(s, spec, result=None, live_front=None, rows=(), status="succeeded") -> str:
    """A study row as revision 0006 holds it, written as the code of its time wrote it."""
    job = crud.create_job(s, Optimisation, spec=spec, n_gen=spec["n_gen"], name=None)
    job.status, job.result, job.live_front = status, result, live_front
    s.commit()
    for position, row in enumerate(rows):
        s.execute(pareto.insert().values(optimisation_id=job.id, position=position, **row))
    s.commit()
    return job.id


@pytest.fixture
def migrated(db_url, tiny_study, tiny_front):
    """Studies of each shape stored at 0006, then `alembic upgrade head`; {shape: id} and the sessions."""
    upgrade(db_url, "0006")
    sessions = sessionmaker(bind=create_db_engine(db_url), expire_on_commit=False)
    with sessions() as s:
        ids = {
            "issue 7": _study(s, OLD_SPEC, OLD_RESULT, rows=[{"x": x, "f": f} for x, f in zip(X, F)]),
            "paper": _study(s, OLD_PAPER, status="queued"),
            "scenario set": _study(s, SET_SPEC, SET_RESULT, rows=[SET_ROW], status="cancelled"),
            "tolerance": _study(s, OLD_SPEC | {"termination": "tolerance", "n_gen": 10}, OLD_RESULT | {"n_gen": 4},
                                rows=[{"x": X[0], "f": F[0]}]),
            "running": _study(s, OLD_SPEC | {"scenario": OLD_SCENARIO | {"kind": "step"}},
                              live_front={"X": X, "F": F}, status="running"),
            "running, constrained": _study(s, SET_SPEC, live_front={"X": [[15000.5]], "F": [[1.5, 280.25]]},
                                           status="running"),
        }
        current = crud.create_job(s, Optimisation, spec=tiny_study.to_dict(), n_gen=1, name=None)
        protocol.claim(s, Optimisation, current.id, stale_after=60.0, max_attempts=5)
        assert protocol.finish(s, Optimisation, current.id, tiny_front, store_result, current.attempts)
        ids["current"] = current.id
        sim = crud.create_job(s, Simulation, request={"scenario": {"kind": "step", "run_time": 3.0}})
        sim.status, sim.summary = "succeeded", {"objectives": {"f1": 1.25, "f2": 280.5}, "comfort": "not uncomfortable"}
        s.commit()
        ids["simulation"] = sim.id
    upgrade(db_url)
    return ids, sessions


def _job(s, job_id):
    return crud.get_job(s, Optimisation, job_id)


def test_every_stored_spec_is_in_the_current_shape(migrated):
    ids, sessions = migrated
    with sessions() as s:
        for shape, job_id in ids.items():
            if shape != "simulation":
                spec = _job(s, job_id).spec
                assert StudySpec.model_validate(spec).to_dict() == spec, shape  # as the current code writes it
        assert StudySpec.model_validate(_job(s, ids["paper"]).spec) == PAPER  # the paper study stored before
        old = StudySpec.model_validate(_job(s, ids["issue 7"]).spec)
        assert old.scenarios[0].run_time == 5.0 and old.objective_names == ["f2", "f1", "f3"]  # ran 5 s then
        assert StudySpec.model_validate(_job(s, ids["running"]).spec).scenarios[0].run_time == 3.0
        stored = [sc for job_id in ids.values() if (job := _job(s, job_id)) for sc in job.spec["scenarios"]]
        assert stored and not any("run_time" in sc for sc in stored)  # Scenario need not read a run_time any more
        simulation = crud.get_job(s, Simulation, ids["simulation"])
        request = simulation.request
        assert simulation.summary["metrics"] == {"f1": 1.25, "f2": 280.5}  # what a summary of before issue 10 measured
        assert request["scenario"]["duration"] == 3.0 and "run_time" not in request["scenario"]
        assert SimulationRequest.model_validate(request).scenario.model_dump(mode="json") == request["scenario"]


def test_a_front_stored_before_scenario_sets_reads_as_a_front(migrated):
    ids, sessions = migrated
    with sessions() as s:
        job = _job(s, ids["issue 7"])
        front = build_front(s, job)
        csv_text = front_csv(front)
    assert front.final and front.X == X and front.F == F  # bit for bit
    assert front.G == [[], []] and front.G_scenario == [[], []] and front.feasible == [True, True] and front.feasible_found
    assert front.aggregates == ["mean"] * 3 and front.constraints == [] and front.nominal is None
    assert [(sc.name, sc.run_time, sc.mass_on_board_kg) for sc in front.scenarios] == [("road, 80 kg", 5.0, 80.0)]
    assert front.metrics == {"road, 80 kg": {"f2": [F[0][0], F[1][0]], "f1": [F[0][1], F[1][1]],
                                             "f3": [F[0][2], F[1][2]]}}
    # the pair norms by column renamed by their objectives: the first two are f2 and f1
    assert front.norms == {"1": [1.0, 2.0], "2": [0.7, 1.4], "inf": [0.5, 1.0], "f2f1": [0.1, 0.2],
                           "f1f3": [0.3, 0.4], "f2f3": [0.5, 0.6]}
    assert front.termination_reason == "n_gen" and job.stop_reason == "n_gen" and front.model == "paper"
    assert csv_text.splitlines()[0].startswith("index,K_s [N/m],N_s [N s/m],f2 [N],f1 [m/s^2],f3 [m],feasible,")
    assert len(csv_text.splitlines()) == 3  # no nominal row: it was not evaluated


def test_a_scenario_set_front_of_before_issue_11_and_the_stop_reasons(migrated):
    ids, sessions = migrated
    with sessions() as s:
        cancelled, tolerance = _job(s, ids["scenario set"]), _job(s, ids["tolerance"])
        front = build_front(s, cancelled)
        assert front.termination_reason == "cancelled" and cancelled.stop_reason == "cancelled"
        assert front.G_scenario == [["step"]]  # f3 is largest in the empty chair's scenario
        assert build_front(s, tolerance).termination_reason == "ftol" and tolerance.stop_reason == "ftol"
    assert front.X == [SET_ROW["x"]] and front.G == [SET_ROW["g"]] and front.metrics == {
        name: {metric: [value] for metric, value in by_metric.items()} for name, by_metric in SET_ROW["metrics"].items()}
    assert front.scenarios[0].step_time == 1.5 and front.nominal is None and front.norms == SET_RESULT["norms"]


def _current_fields(kind: str) -> list[str]:
    """The fields of a front's scenario of this kind as the current code writes it (study.py's scenarios())."""
    written = KINDS[kind]().as_dict() | {"name": "x", "mass_on_board_kg": 0.0}
    return list(FrontScenario.model_validate(written).model_dump())


def test_every_front_scenario_has_the_fields_of_a_current_one(migrated, tiny_front):
    """Of a current one of its kind (migrations 0007, then 0009: the kinds' shape of issue 17)."""
    ids, sessions = migrated
    assert list(tiny_front.scenarios[0].model_dump()) == _current_fields(tiny_front.scenarios[0].kind)
    with sessions() as s:
        for shape in ("issue 7", "scenario set", "tolerance", "current"):
            for scenario in build_front(s, _job(s, ids[shape])).scenarios:
                assert list(scenario.model_dump()) == _current_fields(scenario.kind), shape


def test_live_fronts_say_which_designs_are_feasible(migrated):
    ids, sessions = migrated
    with sessions() as s:
        running = build_front(s, _job(s, ids["running"]))
        constrained = build_front(s, _job(s, ids["running, constrained"]))
    assert not running.final and running.X == X and running.feasible == [True, True]
    assert not constrained.final and constrained.X == []  # its feasibility is unknown: no front until its next write


def test_a_current_front_is_unchanged_and_the_rows_are_complete(migrated, tiny_front):
    ids, sessions = migrated
    with sessions() as s:
        assert stored_front(s, _job(s, ids["current"])) == tiny_front
        rows = s.scalars(sa.select(ParetoSolution)).all()
        assert rows and all(r.g is not None and r.feasible is not None and r.metrics is not None for r in rows)
        with pytest.raises(sa.exc.IntegrityError):  # the columns are not null now
            s.execute(pareto.insert().values(optimisation_id=ids["current"], position=99, x=[1.0], f=[1.0, 2.0],
                                             g=[], feasible=None, metrics={}))
            s.commit()
