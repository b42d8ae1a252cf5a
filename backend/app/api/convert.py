"""Request bodies to science objects; the science's own validation errors become 422s."""

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from fastapi.exceptions import RequestValidationError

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


def build_spec(body: OptimisationCreate) -> StudySpec:
    """The StudySpec of a request (422 if the science rejects it)."""
    data = body.model_dump(exclude={"name"})
    variables = data.pop("variables")
    with science_errors():
        kwargs: dict[str, Any] = dict(data, scenario=Scenario(**data["scenario"]), objectives=tuple(data["objectives"]))
        if variables is not None:
            kwargs["variables"] = {name: tuple(bounds) for name, bounds in variables.items()}
        return StudySpec(**kwargs)


def check_simulation(body: SimulationCreate) -> dict[str, Any]:
    """Validate a simulation request against the science; returns the request to store."""
    request = body.model_dump()
    with science_errors():
        Scenario(**request["scenario"])
        params = Parameters().replace(**request["overrides"])
        if request["user_mass"]:
            params.with_user()
    return request
