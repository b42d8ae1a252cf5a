"""Defaults a client needs to build its forms: parameters, design variables, metrics, scenarios, presets."""

from typing import Any

from fastapi import APIRouter

from wheelchair.metrics import METRICS
from wheelchair.fields import EXTRA_VARIABLES
from wheelchair.model import PARAMETER_INFO, Parameters
from wheelchair.parameters import MODEL_PARAMETERS, MODELS
from wheelchair.presets import PRESETS
from wheelchair.scenarios import KINDS, ROAD_CLASSES, RandomRoadScenario
from wheelchair.simulate import START_OPTIONS
from wheelchair.study import DESIGN_VARIABLES, OBJECTIVES, StudySpec

router = APIRouter(prefix="/defaults", tags=["defaults"])


@router.get("/parameters")
def read_parameters() -> list[dict[str, Any]]:
    """Every model parameter with its unit, description and default value."""
    nominal = Parameters()
    return [
        {"name": name, "unit": unit, "description": description, "default": getattr(nominal, name)}
        for name, (unit, description) in PARAMETER_INFO.items()
    ]


@router.get("/models")
def read_models() -> list[dict[str, Any]]:
    """The chair's models (a simulation's or a study's `model`; the first is the default): each with its
    parameters (name, unit, description, default; `--set` or `overrides`) and the design variables it offers
    (unit and suggested bounds: the default set, then tyre damping and, in the pitch model, k_s, k_u and the seat)."""
    nominal = Parameters()
    every = DESIGN_VARIABLES | EXTRA_VARIABLES
    return [{"name": name, "description": description,
             "parameters": [{"name": p, "unit": PARAMETER_INFO[p][0], "description": PARAMETER_INFO[p][1],
                             "default": getattr(nominal, p)} for p in MODEL_PARAMETERS[name]],
             "design_variables": [{"name": v, "unit": unit, "lb": lb, "ub": ub, "default_set": v in DESIGN_VARIABLES}
                                  for v, (unit, lb, ub) in every.items() if v in MODEL_PARAMETERS[name]]}
            for name, description in MODELS.items()]


@router.get("/design-variables")
def read_design_variables() -> list[dict[str, Any]]:
    """Design variables with units and default bounds: the default set (the paper's Tab. 5); /models lists every
    variable a model offers."""
    return [{"name": name, "unit": unit, "lb": lb, "ub": ub} for name, (unit, lb, ub) in DESIGN_VARIABLES.items()]


@router.get("/objectives")
def read_objectives() -> list[dict[str, Any]]:
    """Every metric, each of which can be an objective (minimised) or a constraint: unit and meaning.

    `paper` marks the paper's objectives (f1, f2, f3 and the weighted f1w).
    """
    return [{"name": name, "unit": metric.unit, "description": metric.description, "paper": name in OBJECTIVES}
            for name, metric in METRICS.items()]


@router.get("/presets")
def read_presets() -> dict[str, Any]:
    """The ready studies (paper, engineering) as request bodies, to post as they are or to start a form from."""
    return {name: spec.to_dict() for name, spec in PRESETS.items()}


@router.get("/scenarios")
def read_scenarios() -> dict[str, Any]:
    """Scenario kinds (paper mass, default duration), ISO 8608 road classes, start options, defaults.

    Each kind's fields, with their labels, units and bounds, are its schema in the OpenAPI document."""
    kinds = [{"kind": kind, "description": cls.description(), "default_mass": cls.paper_mass,
              "default_duration": cls.model_validate({}).run_time} for kind, cls in KINDS.items()]
    defaults = RandomRoadScenario().model_dump()
    return {"kinds": kinds, "road_classes": ROAD_CLASSES, "start_options": START_OPTIONS, "defaults": defaults}


@router.get("/")
def read_defaults() -> dict[str, Any]:
    """Everything above in one response, plus the default study settings."""
    return {
        "parameters": read_parameters(),
        "models": read_models(),
        "design_variables": read_design_variables(),
        "objectives": read_objectives(),
        "scenarios": read_scenarios(),
        "study": StudySpec().to_dict(),
        "presets": read_presets(),
    }
