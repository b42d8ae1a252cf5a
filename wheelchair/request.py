"""The base of every request the science accepts (a scenario, a simulation, a study).

A request is a frozen pydantic model: unknown fields, NaN and infinities are refused, and each
refusal names its field (`loc`) with a message. The CLI, the API and the worker all build these
models, so they accept and refuse the same values with the same message. A rule that spans
fields raises `refuse(loc, message)`, which puts the error at the field it names.
"""
from __future__ import annotations

from typing import Any, NoReturn

from pydantic import BaseModel, ConfigDict, ValidationError
from pydantic_core import InitErrorDetails, PydanticCustomError


class Request(BaseModel):
    """A validated, immutable request; `model_dump(mode="json")` is its stored JSON."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


def refuse(loc: tuple[str | int, ...], message: str, value: Any, kind: str = "value_error") -> NoReturn:
    """Raise from a validator an error at `loc` (relative to the model being validated).

    pydantic prefixes the loc of a ValidationError raised inside a validator with the
    validator's own place, so a rule over a whole dict or model can name one entry of it.
    """
    error = PydanticCustomError(kind, message)  # no "Value error, " prefix: the message reads as written
    raise ValidationError.from_exception_data("request", [InitErrorDetails(type=error, loc=loc, input=value)])


def refuse_together(field: str, values: dict[str, float], reason: str) -> NoReturn:
    """Refuse the values of `field` that are together the cause of `reason`: at the one, if one, else at the
    field, each named with its value ("the paper's values" where there are none)."""
    names = sorted(values)
    changed = ", ".join(f"{name} = {values[name]:g}" for name in names) or "the paper's values"
    one = len(names) == 1
    refuse((field, names[0]) if one else (field,), f"{changed}: {reason}", values[names[0]] if one else values)


def error(message: str, kind: str = "value_error") -> PydanticCustomError:
    """An error at the validator's own field, with the message as written."""
    return PydanticCustomError(kind, message)


def relocate(err: ValidationError, prefix: tuple[str | int, ...]) -> ValidationError:
    """The errors of `err` moved under `prefix`, messages as written (a value read in place of another field)."""
    details = [InitErrorDetails(type=PydanticCustomError(e["type"], e["msg"]), loc=(*prefix, *e["loc"]),
                                input=e.get("input")) for e in err.errors()]
    return ValidationError.from_exception_data("request", details)
