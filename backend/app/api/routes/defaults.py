"""Defaults a client needs to build its forms: parameters, design variables, metrics, scenarios, presets."""

from typing import Any

from fastapi import APIRouter

from wheelchair.metrics import METRICS
from wheelchair.model import PARAMETER_INFO, Parameters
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


@router.get("/design-variables")
def read_design_variables() -> list[dict[str, Any]]:
    """Design variables with units and default bounds."""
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
        "design_variables": read_design_variables(),
        "objectives": read_objectives(),
        "scenarios": read_scenarios(),
        "study": StudySpec().to_dict(),
        "presets": read_presets(),
    }
