"""Request bodies to science objects; the science's own validation errors and the service limits become 422s."""

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from fastapi import HTTPException, status
from fastapi.exceptions import RequestValidationError

from backend.app.core.config import Settings
from backend.app.schemas import OptimisationCreate, SimulationCreate
from wheelchair.model import ParameterError, Parameters
from wheelchair.scenarios import Scenario, ScenarioError
from wheelchair.study import StudyError, StudySpec


def _error(loc: tuple[str | int, ...], msg: str, value: Any = None) -> RequestValidationError:
    return RequestValidationError([{"type": "value_error", "loc": loc, "msg": msg, "input": value}])


@contextmanager
def science_errors() -> Iterator[None]:
    """Turn ScenarioError, ParameterError and StudyError into a 422 naming the field."""
    try:
        yield
    except ScenarioError as exc:
        raise _error(("body", "scenario", exc.name), exc.reason) from exc
    except ParameterError as exc:
        raise _error(("body", "overrides", exc.name), exc.reason) from exc
    except StudyError as exc:
        raise _error(("body", *exc.name.split(".")), exc.reason) from exc


def _at_most(loc: tuple[str, ...], what: str, value: float, setting: str, limit: float) -> None:
    if value > limit:
        raise _error(("body", *loc), f"{what} {value} is over the limit {setting}={limit}", value)


def check_scenario_limits(scenario: Scenario, settings: Settings) -> None:
    """Run duration (the scenario's default included) and road sines within the settings."""
    _at_most(("scenario", "duration"), "run duration (s)", scenario.run_time, "MAX_RUN_DURATION", settings.MAX_RUN_DURATION)
    _at_most(("scenario", "n_sines"), "n_sines", scenario.n_sines, "MAX_SINES", settings.MAX_SINES)


def build_spec(body: OptimisationCreate, settings: Settings) -> StudySpec:
    """The StudySpec of a request (422 if the science rejects it or it exceeds a limit)."""
    data = body.model_dump(exclude={"name"})
    variables = data.pop("variables")
    with science_errors():
        kwargs: dict[str, Any] = dict(data, scenario=Scenario(**data["scenario"]), objectives=tuple(data["objectives"]))
        if variables is not None:
            kwargs["variables"] = {name: tuple(bounds) for name, bounds in variables.items()}
        spec = StudySpec(**kwargs)
    _at_most(("pop_size",), "pop_size", spec.pop_size, "MAX_POP_SIZE", settings.MAX_POP_SIZE)
    _at_most(("n_gen",), "n_gen", spec.n_gen, "MAX_GENERATIONS", settings.MAX_GENERATIONS)
    evaluations = spec.pop_size * spec.n_gen
    _at_most(("n_gen",), "pop_size * n_gen evaluations", evaluations, "MAX_EVALUATIONS", settings.MAX_EVALUATIONS)
    check_scenario_limits(spec.scenario, settings)
    return spec


def check_simulation(body: SimulationCreate, settings: Settings) -> dict[str, Any]:
    """Validate a simulation request against the science and the limits; returns the request to store."""
    request = body.model_dump()
    with science_errors():
        scenario = Scenario(**request["scenario"])
        params = Parameters().replace(**request["overrides"])
        if request["user_mass"]:
            params.with_user()
    check_scenario_limits(scenario, settings)
    return request


def check_active_limit(active: int, setting: str, limit: int, what: str) -> None:
    """429 when a key already has `limit` unfinished jobs of this kind."""
    if active >= limit:
        raise HTTPException(
            status_code=status.HTTP_429_TOO_MANY_REQUESTS,
            detail=f"this key already has {active} queued or running {what}, the limit {setting}={limit}; "
            "wait for one to finish or cancel one",
            headers={"Retry-After": "10"},
        )
