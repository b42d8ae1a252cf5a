"""The service's own ceilings on a request (MAX_* settings): each a 422 naming the field and the setting.

The request itself (bounds, types, cross-field rules) is checked by its declaration in the
science package when FastAPI reads the body; these limits can only tighten it.
"""

import math
from typing import Any

from fastapi import HTTPException, status
from fastapi.exceptions import RequestValidationError

from backend.app.core.config import Settings
from backend.app.schemas import EvaluationCreate, OptimisationCreate, SimulationCreate
from wheelchair.batch import TABLE_STEP
from wheelchair.scenarios import RandomRoadScenario, Scenario
from wheelchair.study import StudySpec


def _error(loc: tuple[str | int, ...], msg: str, value: Any = None) -> RequestValidationError:
    return RequestValidationError([{"type": "value_error", "loc": loc, "msg": msg, "input": value}])


def _at_most(loc: tuple[str | int, ...], what: str, value: float, setting: str, limit: float) -> None:
    if value > limit:
        raise _error(("body", *loc), f"{what} {value} is over the limit {setting}={limit}", value)


def road_terms(scenario: Scenario) -> int:
    """A random road's sines x its points tabulated every TABLE_STEP over the distance driven (0 for other kinds)."""
    if not isinstance(scenario, RandomRoadScenario):
        return 0
    return scenario.n_sines * math.ceil(scenario.speed * scenario.run_time / TABLE_STEP)


def check_scenario_limits(scenario: Scenario, settings: Settings, loc: tuple[str | int, ...] = ("scenario",)) -> None:
    """Run duration (the scenario's default, one road period, included), road sines and road work within the settings."""
    _at_most((*loc, "duration"), "run duration (s)", scenario.run_time, "MAX_RUN_DURATION", settings.MAX_RUN_DURATION)
    if isinstance(scenario, RandomRoadScenario):
        _at_most((*loc, "n_sines"), "n_sines", scenario.n_sines, "MAX_SINES", settings.MAX_SINES)
    _at_most((*loc, "n_sines"), "road work (n_sines x the road's points every 0.5 mm over speed x duration)",
             road_terms(scenario), "MAX_ROAD_TERMS", settings.MAX_ROAD_TERMS)


def build_spec(body: OptimisationCreate, settings: Settings) -> StudySpec:
    """The StudySpec of a request (422 if it exceeds a limit)."""
    spec = body.spec()
    _at_most(("pop_size",), "pop_size", spec.pop_size, "MAX_POP_SIZE", settings.MAX_POP_SIZE)
    _at_most(("n_gen",), "n_gen", spec.n_gen, "MAX_GENERATIONS", settings.MAX_GENERATIONS)
    evaluations = spec.pop_size * spec.n_gen
    _at_most(("n_gen",), "pop_size * n_gen evaluations", evaluations, "MAX_EVALUATIONS", settings.MAX_EVALUATIONS)
    _at_most(("scenarios",), "number of scenarios", len(spec.scenarios), "MAX_SCENARIOS", settings.MAX_SCENARIOS)
    for i, scenario in enumerate(spec.scenarios):
        check_scenario_limits(scenario, settings, ("scenarios", i))
    simulated = evaluations * sum(s.run_time for s in spec.scenarios)
    _at_most(("scenarios",), "simulated seconds (pop_size * n_gen * the scenarios' durations)", round(simulated),
             "MAX_SIMULATED_SECONDS", settings.MAX_SIMULATED_SECONDS)
    return spec


def check_simulation(body: SimulationCreate, settings: Settings) -> dict[str, Any]:
    """Check a simulation request against the limits; returns the request to store (its JSON)."""
    check_scenario_limits(body.scenario, settings)
    return body.model_dump(mode="json", exclude={"label", "reuse"})  # the science's request; the label has its column


def check_max_points(max_points: int | None, settings: Settings) -> None:
    """Downsampled time histories: at most the samples stored per series (422 otherwise)."""
    limit = settings.SIMULATION_STORE_MAX_POINTS
    if max_points is not None and max_points > limit:
        raise _error(("query", "max_points"), f"max_points {max_points} is over the limit "
                     f"SIMULATION_STORE_MAX_POINTS={limit} (no more samples are stored)", max_points)


def check_active_limit(active: int, setting: str, limit: int, what: str) -> None:
    """429 when a key already has `limit` unfinished jobs of this kind."""
    if active >= limit:
        raise HTTPException(
            status_code=status.HTTP_429_TOO_MANY_REQUESTS,
            detail=f"this key already has {active} queued or running {what}, the limit {setting}={limit}; "
            "wait for one to finish or cancel one",
            headers={"Retry-After": "10"},
        )


def check_evaluation(body: EvaluationCreate, settings: Settings) -> dict[str, Any]:
    """Check an evaluation against the limits; returns the request to store (its JSON)."""
    where = "scenarios" if body.scenarios is not None else "matrix"
    for i, scenario in enumerate(body.cases):
        check_scenario_limits(scenario, settings, (where, i) if where == "scenarios" else (where,))
    runs = len(body.designs) * (1 + 2 * len(body.sensitivity))
    simulated = runs * sum(s.run_time for s in body.cases)
    _at_most((where,), "simulated seconds (designs x (1 + 2 x sensitivity variables) x the scenarios' durations)",
             round(simulated), "MAX_EVALUATION_SECONDS", settings.MAX_EVALUATION_SECONDS)
    return body.model_dump(mode="json", exclude={"label", "reuse"})
