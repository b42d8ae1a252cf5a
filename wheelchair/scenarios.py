"""Named load cases, one class per kind: the paper's random road, step and bump, a bump on the road, a curb descent.

A kind is a subclass of `Scenario` with a `kind` literal; declaring the class is all it takes: it owns
its fields (defaults, bounds, description, and in `json_schema_extra` the label, unit and CLI flag
that the dashboard's form and the command line are built from), its run time, its time step, its
paper mass, its label and its excitation. `AnyScenario` is the union of the declared kinds,
discriminated on `kind` (a body without one is a random road), as the requests' field type;
`Scenario(kind=..., ...)` and `Scenario.model_validate(...)` build the kind's class.
A scenario carries its own load: `user_mass_kg` on top of the chair's sprung mass.

`scenario_schema()` is the union's JSON schema; `python -m wheelchair.scenarios` writes it to
SCHEMA_FILE, which `cli` reads for `--help` without pydantic (docs/performance.md, "Start-up").
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, field_validator, model_serializer, model_validator
from pydantic.json_schema import JsonDict
from pydantic_core import InitErrorDetails, PydanticCustomError, core_schema

from .fields import MAX_DURATION, PAPER_DURATION, PAPER_PHI0, ROAD_CLASSES
from .parameters import PARAMETER_NAMES, ParameterError, Parameters
from .request import Request, error, refuse
from .road import RandomRoad, RoadBump, RoadCurb, RoadExcitation, bump_inputs, step_inputs

__all__ = ["PAPER_DURATION", "ROAD_CLASSES", "AnyScenario", "BumpScenario", "CurbScenario", "KINDS", "RandomRoadScenario",
           "RoadBumpScenario", "Scenario", "StepScenario", "scenario_schema"]

# The batched kernel's RK4 step, s (batch.py; docs/performance.md): 5 ms on a random road, where every
# metric is within 0.2 % of the accurate simulator; half of it on a sharp edge (step, bump, curb), where
# 5 ms gives peaks and VDV only within 0.7 % and 2.5 ms within 0.2 %.
ROAD_TIME_STEP, SHOCK_TIME_STEP = 5e-3, 2.5e-3
BUMP_REAR_DELAY = 0.5  # s between the bump case's pulse under the front and under the rear (the paper's)
CURB_RAMP = 0.005  # m over which the kerb's edge falls (RoadCurb): a tyre at walking speed leaves the road
PAPER_OMEGA = (RandomRoad.omega_min, RandomRoad.omega_max)  # rad/m, the paper's band (Tab. 6), whatever the speed
MAX_BAND_HZ = 50.0  # Hz, a road's band at its speed: well above the chair's modes, a quarter of the 5 ms step's rate
DEFAULT_KIND = "random"  # a scenario body without a kind
SCHEMA_FILE = Path(__file__).with_name("scenario_schema.json")

ParameterName = Literal[PARAMETER_NAMES]  # type: ignore[valid-type]
KINDS: dict[str, type[Scenario]] = {}  # kind -> its class, in the order declared


def described(default: Any, label: str, description: str, unit: str = "", flag: str | None = "", help: str = "",
              placeholder: str = "", **rules: Any) -> Any:
    """A field with, in its schema, the form's label, unit, short help and placeholder and the CLI's flag
    ("": --NAME; None: no flag)."""
    extra: JsonDict = {"label": label, "unit": unit}
    if flag != "":
        extra["flag"] = flag
    extra |= {k: v for k, v in (("help", help), ("placeholder", placeholder)) if v}
    return Field(default, description=description, json_schema_extra=extra, **rules)


def _kind_extras(schema: JsonDict, cls: Any) -> None:
    """A kind's schema also gives its label, paper mass and default duration (the form shows them)."""
    schema.update(label=getattr(cls, "label_text", None), paper_mass=cls.paper_mass, default_duration=cls.default_duration)


# ---- the union of the kinds (before the classes: each kind joins it as it is declared) --------------------

_ADAPTERS: list[TypeAdapter] = []  # the TypeAdapter of AnyScenario, once built


def _own_fields(cls: type[Scenario], data: Any) -> Any:
    """The stored shape before issue 17 was every kind's fields in one object: another kind's field is dropped
    (that shape ignored it), an unknown one stays and is refused. Migration 0007 kept that shape; a migration
    to the kinds' shape writes `Scenario.model_validate(flat).model_dump(mode="json")`, and this goes then."""
    if not isinstance(data, dict):
        return data
    others = {name for kind in KINDS.values() for name in kind.model_fields} - set(cls.model_fields)
    return {k: v for k, v in data.items() if k not in others}


def _without_derived_run_time(cls: type[Scenario], data: Any) -> Any:
    """A scenario as `as_dict` writes it reads back: its run_time, if it is the one the other fields give, is dropped.

    A random road written before issue 10 without a duration ran for PAPER_DURATION; that record
    reads back as the duration it ran for. Any other run_time stays and is refused as an unknown
    field: the run time is set by `duration`.
    """
    if not (isinstance(data, dict) and "run_time" in data):
        return data
    rest = {k: v for k, v in data.items() if k != "run_time"}
    try:
        derived = cls.model_validate(rest).run_time
    except ValidationError:
        return rest  # refused for its own fields
    if data["run_time"] == derived:
        return rest
    if rest.get("duration") is None and cls is RandomRoadScenario and data["run_time"] == PAPER_DURATION:
        return rest | {"duration": PAPER_DURATION}
    return data


def _kind_choices() -> str:
    """pydantic's message for a Literal, over the declared kinds."""
    names = [repr(kind) for kind in KINDS]
    return "Input should be " + (" or ".join([", ".join(names[:-1]), names[-1]]) if len(names) > 1 else names[0])


def _without_tag(err: ValidationError, tag: str) -> ValidationError:
    """The union's errors at the kind's own fields: without the kind that pydantic puts first in each loc."""
    details = [InitErrorDetails(type=PydanticCustomError(e["type"], e["msg"]), input=e.get("input"),
                                loc=tuple(e["loc"][1:] if e["loc"][:1] == (tag,) else e["loc"])) for e in err.errors()]
    return ValidationError.from_exception_data("request", details)


def _read_any(data: Any, handler: core_schema.ValidatorFunctionWrapHandler) -> Any:
    """A body without a kind is a random road; an unknown kind is refused at `kind`."""
    if isinstance(data, Scenario):
        return handler(data)
    if not isinstance(data, dict):
        raise error("expected an object of the scenario's fields")
    kind = data.get("kind", DEFAULT_KIND)
    if not (isinstance(kind, str) and kind in KINDS):
        refuse(("kind",), _kind_choices(), kind, "literal_error")
    try:
        return handler(data | {"kind": kind})
    except ValidationError as err:
        raise _without_tag(err, kind) from None


def _subclasses(cls: type[BaseModel]) -> list[type[BaseModel]]:
    return [c for sub in cls.__subclasses__() for c in (sub, *_subclasses(sub))]


def rebuild_requests() -> None:
    """Every request model built before a kind was declared takes the new union (the kinds of this module are
    declared before any request exists; a kind declared elsewhere, e.g. in a test, after)."""
    _ADAPTERS.clear()
    for model in _subclasses(BaseModel):
        if not issubclass(model, Scenario) and getattr(model, "__pydantic_complete__", False) and _has_scenarios(model):
            model.model_rebuild(force=True)


def _has_scenarios(model: type[BaseModel]) -> bool:
    return any(isinstance(m, _DeclaredKinds) for field in model.model_fields.values()
               for m in [*field.metadata, *_metadata(field.annotation)])


def _metadata(annotation: Any) -> list[Any]:
    """The Annotated metadata inside a field's type (list[AnyScenario] included)."""
    found = list(getattr(annotation, "__metadata__", ()))
    for arg in getattr(annotation, "__args__", ()):
        found += _metadata(arg)
    return found


class _DeclaredKinds:
    """The schema of `AnyScenario`: the union of KINDS as it stands when a request model is built."""

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> core_schema.CoreSchema:
        union: Any = Annotated[Union[tuple(KINDS.values())], Field(discriminator="kind")]  # type: ignore[valid-type]
        return core_schema.no_info_wrap_validator_function(_read_any, handler.generate_schema(union))


# ---- the kinds -------------------------------------------------------------------------------------------

class Scenario(Request):
    """The base of every kind: a load case with its name, run length and the user's mass on board."""

    model_config = ConfigDict(json_schema_extra=_kind_extras)

    label_text: ClassVar[str]  # the kind in a scenario's label and in the form's choice of kind
    paper_mass: ClassVar[float] = 50.0  # kg, the sprung mass the paper uses for this case
    default_duration: ClassVar[float | None] = 3.0  # s when `duration` is unset (None: the kind derives it)
    time_step: ClassVar[float] = SHOCK_TIME_STEP  # the batched kernel's RK4 step for this kind, s

    kind: str
    name: str | None = described(None, "Name (optional)", "the scenario's name in a study's results (unset: made from "
                                 "its kind and load, e.g. 'paper road, 80 kg'; names are unique within a study)",
                                 flag=None, placeholder="made from kind and load", min_length=1, max_length=60)
    duration: float | None = described(None, "Duration", "run length, s (unset: the kind's default; a random road "
                                       "runs one period of its sum of sines, 17.165 s for the paper's road at 8 km/h)",
                                       "s", gt=0, le=MAX_DURATION)
    user_mass_kg: float = described(0.0, "User's mass on board", "the user's mass on board, kg, on top of the chair's "
                                    "sprung mass (0: an empty chair)", "kg", help="0: an empty chair", ge=0, le=250)
    overrides: dict[ParameterName, float] = described(
        {}, "Parameters of this case", "parameter name -> value (SI units) in this scenario only, validated like "
        "--set: what is not known, for robust design (e.g. k_s 0.25 and 0.35, or tyre damping at half and twice "
        "its value); a design's own values (its variables, or --set) take precedence", flag=None)

    @model_validator(mode="after")
    def _a_valid_chair(self) -> Scenario:
        """The overrides give a valid chair (ParameterError names the parameter)."""
        try:
            self.chair()
        except ParameterError as err:
            refuse(("overrides", err.name), err.reason, self.overrides.get(err.name))
        return self

    @model_serializer(mode="wrap")
    def _without_no_overrides(self, handler: Any) -> Any:
        """No overrides, no key: a scenario's record stays as it was before scenarios had them."""
        data = handler(self)
        if isinstance(data, dict) and not self.overrides:
            data.pop("overrides", None)
        return data

    def chair(self, design: dict[str, float] | None = None, fixed: dict[str, float] | None = None) -> Parameters:
        """The paper's chair for this case (its m_s) with a study's fixed parameters, then the scenario's
        overrides, then the design's values: each wins over the ones before."""
        return Parameters(m_s=self.default_mass()).replace(**((fixed or {}) | self.overrides | (design or {})))

    def __new__(cls, *args: Any, **data: Any) -> Scenario:
        """`Scenario(kind=..., ...)` is the kind's class (an unknown kind is refused as `model_validate` would)."""
        if cls is Scenario:
            chosen = KINDS.get(data.get("kind", DEFAULT_KIND))
            return chosen.__new__(chosen) if chosen else Scenario.model_validate(data)
        return super().__new__(cls)

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        """A subclass whose `kind` has a default is a kind: it joins the union (requests built before rebuild)."""
        super().__pydantic_init_subclass__(**kwargs)
        kind = cls.model_fields["kind"].default
        if isinstance(kind, str):
            KINDS[kind] = cls
            rebuild_requests()

    @classmethod
    def model_validate(cls, obj: Any, *args: Any, **kwargs: Any) -> Any:
        """On `Scenario`, the kind's class that `obj["kind"]` names; on a kind, that kind."""
        if cls is Scenario:
            return _adapter().validate_python(obj, *args, **kwargs)
        return super().model_validate(obj, *args, **kwargs)

    @model_validator(mode="before")
    @classmethod
    def _read_record(cls, data: Any) -> Any:
        if not isinstance(data, (dict, Scenario)):  # one message in python and JSON modes
            raise error("expected an object of the scenario's fields")
        return _without_derived_run_time(cls, _own_fields(cls, data))

    @property
    def run_time(self) -> float:
        """The length of the run, s: `duration`, else the kind's default."""
        return float(self.duration) if self.duration is not None else self.default_run_time()

    def default_run_time(self) -> float:
        assert self.default_duration is not None, f"{type(self).__name__} derives its run time"
        return self.default_duration

    def default_mass(self) -> float:
        """The sprung mass the paper uses for this case, kg."""
        return self.paper_mass

    @classmethod
    def description(cls) -> str:
        """The kind, as users read it (the class's docstring)."""
        return " ".join((cls.__doc__ or "").split())

    def title(self) -> str:
        """The kind in a scenario's label, e.g. 'curb 10 cm'."""
        return self.label_text

    def label(self, user_mass_kg: float | None = None) -> str:
        """The name a study gives an unnamed scenario: its kind and load, e.g. 'paper road, 80 kg' or 'curb 10 cm'.

        `user_mass_kg` is the mass on board if the study adds to the scenario's own (StudySpec.user_mass).
        """
        mass = self.user_mass_kg if user_mass_kg is None else user_mass_kg
        return f"{self.title()}, {mass:g} kg" if mass > 0 else self.title()

    def excitation(self) -> Any:
        """The input functions U_f, U_r of this case (see road.py)."""
        raise NotImplementedError

    def as_dict(self) -> dict:
        """The JSON of the scenario with its run time (which reads back, see _without_derived_run_time)."""
        return self.model_dump(mode="json") | {"run_time": self.run_time}


class OnTheRoad(Scenario):
    """A chair driven along a road profile at constant speed (not a kind itself)."""

    speed_kmh: float = described(8.0, "Speed", "driving speed on the road, km/h", "km/h", gt=0, le=60)

    @property
    def speed(self) -> float:
        """Driving speed, m/s."""
        return self.speed_kmh / 3.6

    def road(self) -> Any:
        raise NotImplementedError

    def excitation(self) -> RoadExcitation:
        return RoadExcitation(self.road(), self.speed)


ROAD_CLASS_NAMES = tuple(ROAD_CLASSES)
# A name, not a call, inside Literal[] keeps mypy's alias: Any.
RoadClass = Literal[ROAD_CLASS_NAMES]  # type: ignore[valid-type]
ROAD_CLASS_CHOICES = {c: f"class {c}, Φ0 = {phi0:g} m²/(rad/m)" for c, phi0 in ROAD_CLASSES.items()}


class RandomRoadScenario(OnTheRoad):
    """random road of an ISO 8608 spectrum driven at constant speed (paper Tab. 6: Phi_0 = 5e-6, 8 km/h): an ISO
    class, or a Phi_0, else the paper's"""

    label_text: ClassVar[str] = "random road"
    default_duration: ClassVar[float | None] = None  # one period of the road
    time_step: ClassVar[float] = ROAD_TIME_STEP

    kind: Literal["random"] = described("random", "Excitation", "the load case", flag="--scenario")
    road_class: RoadClass | None = Field(None, description="ISO 8608 class A..H, by its mean Phi_0 (give this or "
                                         "phi0, not both)", json_schema_extra={
                                             "label": "Road roughness (ISO 8608)", "unit": "", "flag": "--road-class",
                                             "unset": f"paper, Φ0 = {PAPER_PHI0:g} m²/(rad/m)",
                                             "choices": dict(ROAD_CLASS_CHOICES)})
    phi0: float | None = described(None, "Φ0 at 1 rad/m, instead of a class", "roughness Phi_0 at 1 rad/m, "
                                   f"m^2/(rad/m) (unset, and no road_class: the paper's {PAPER_PHI0:g})",
                                   "m²/(rad/m)", gt=0, le=1)
    road_seed: int = described(0, "Road seed", "seed of the random phases", help="seeds the random phases", ge=0,
                               le=2**32 - 1)
    n_sines: int = described(200, "Sines in the road", "number of sines", ge=2, le=5000)
    band_hz: tuple[float, float] | None = described(
        None, "Band at the speed", "the road's band in Hz at the driving speed, [low, high] (CLI: LOW,HIGH): "
        "Omega spans 2 pi f / v, so the band follows the speed and one period lasts (n_sines - 1) / (high - low) s "
        f"(unset: the paper's Tab. 6, Omega {PAPER_OMEGA[0]:g}..{PAPER_OMEGA[1]:g} rad/m)", "Hz",
        placeholder="e.g. 0.5,20")

    @field_validator("band_hz", mode="before")
    @classmethod
    def _band_from_text(cls, value: Any) -> Any:
        """'0.5,20' (a CLI flag or a form's text) reads as [0.5, 20], and '20' as [20] (one number short)."""
        if isinstance(value, str):
            return value.split(",")
        return [value] if isinstance(value, (int, float)) else value

    @field_validator("band_hz")
    @classmethod
    def _band_in_order(cls, band: tuple[float, float] | None) -> tuple[float, float] | None:
        if band is not None and not 0 < band[0] < band[1] <= MAX_BAND_HZ:
            raise ValueError(f"expected 0 < low < high <= {MAX_BAND_HZ:g} Hz, got {list(band)}")
        return band

    @model_validator(mode="after")
    def _one_road_roughness(self) -> RandomRoadScenario:
        if self.road_class is not None and self.phi0 is not None:
            refuse(("phi0",), "give either road_class or phi0, not both", self.phi0)
        return self

    @model_validator(mode="after")
    def _one_period_within_bounds(self) -> RandomRoadScenario:
        if self.duration is None and self.run_time > MAX_DURATION:
            refuse(("duration",), f"one period of this road lasts {self.run_time:.4g} s, more than {MAX_DURATION:g} s: "
                   "give a duration", None)
        return self

    def default_run_time(self) -> float:
        """One road period at the speed (not / speed, which underflows to 0 for tiny speeds)."""
        return self.road_period() * 3.6 / self.speed_kmh

    def road_period(self) -> float:
        """One period of a random road's sum of sines, 2 pi / dOmega, m (MODEL.md §11): the beats between its
        sines repeat over it (the profile itself only if omega_min is a multiple of dOmega)."""
        return RandomRoad(n_sines=self.n_sines, omega_min=self.omega_band[0], omega_max=self.omega_band[1]).period()

    @property
    def omega_band(self) -> tuple[float, float]:
        """The road's spatial band, rad/m: 2 pi f / v of `band_hz` at the speed, else the paper's Tab. 6."""
        if self.band_hz is None:
            return PAPER_OMEGA
        return 2.0 * math.pi * self.band_hz[0] / self.speed, 2.0 * math.pi * self.band_hz[1] / self.speed

    @property
    def road_phi0(self) -> float:
        if self.road_class is not None:
            return ROAD_CLASSES[self.road_class]
        return PAPER_PHI0 if self.phi0 is None else float(self.phi0)

    def road(self) -> RandomRoad:
        omega_min, omega_max = self.omega_band
        return RandomRoad(phi0=self.road_phi0, n_sines=self.n_sines, omega_min=omega_min, omega_max=omega_max,
                          seed=self.road_seed)

    def title(self) -> str:
        """The road by its roughness: 'paper road', 'class C road', 'road of Φ0 = 2e-05'."""
        if self.road_class is not None:
            road = f"class {self.road_class} road"
        else:
            road = "paper road" if self.phi0 is None else f"road of Φ0 = {self.phi0:g}"
        return road if self.band_hz is None else f"{road} {self.band_hz[0]:g}-{self.band_hz[1]:g} Hz"


class StepScenario(Scenario):
    """rear actuator steps up 5 cm in 10 ms at t = 1.5 s (paper's quarter-car case, m_s = 50 kg)"""

    label_text: ClassVar[str] = "step"

    kind: Literal["step"] = described("step", "Excitation", "the load case", flag="--scenario")
    step_time: float = described(1.5, "Step at", "when the rear actuator steps, s", "s", ge=0, le=MAX_DURATION)
    step_height: float = described(0.05, "Step height", "height of the rear actuator's step, m (< 0: a step down)", "m",
                                   help="< 0: a step down", ge=-0.2, le=0.2)

    def excitation(self) -> Any:
        return step_inputs(t_step=self.step_time, height=self.step_height)


class BumpScenario(Scenario):
    """2 cm actuator pulse under the front at 0.25 s and the rear at 0.75 s (paper's bump case, m_s = 130 kg)"""

    label_text: ClassVar[str] = "bump"
    paper_mass: ClassVar[float] = 130.0
    default_duration: ClassVar[float | None] = 2.0

    kind: Literal["bump"] = described("bump", "Excitation", "the load case", flag="--scenario")
    pulse_time: float = described(0.25, "Pulse under the front at", "when the pulse passes under the front, s (the "
                                  f"rear follows {BUMP_REAR_DELAY:g} s later)", "s",
                                  help=f"the rear follows {BUMP_REAR_DELAY:g} s later", ge=0, le=MAX_DURATION)
    pulse_height: float = described(0.02, "Pulse height", "height of the actuator pulse, m", "m", ge=-0.2, le=0.2)

    def excitation(self) -> Any:
        return bump_inputs(t_front=self.pulse_time, t_rear=self.pulse_time + BUMP_REAR_DELAY, height=self.pulse_height)


class RoadBumpScenario(OnTheRoad):
    """a cosine bump on a flat road driven at constant speed"""

    label_text: ClassVar[str] = "road bump"

    kind: Literal["road_bump"] = described("road_bump", "Excitation", "the load case", flag="--scenario")
    bump_start: float = described(1.0, "Bump starts at", "start of the bump along the road, m", "m", ge=0, le=1000)
    bump_length: float = described(0.5, "Bump length", "length of the bump, m", "m", gt=0, le=100)
    bump_height: float = described(0.02, "Bump height", "bump height, m (< 0: a dip)", "m", help="< 0: a dip", ge=-0.5,
                                   le=0.5)

    def road(self) -> RoadBump:
        return RoadBump(self.bump_start, self.bump_length, self.bump_height)


class CurbScenario(OnTheRoad):
    """rolling off a curb of curb_height at constant speed; the rear tyre follows by the wheelbase (MODEL.md §11)"""

    label_text: ClassVar[str] = "curb"

    kind: Literal["curb"] = described("curb", "Excitation", "the load case", flag="--scenario")
    curb_start: float = described(1.0, "Curb edge at", "distance to the curb's edge, m", "m", ge=0, le=1000)
    curb_height: float = described(0.05, "Curb height", "height of the curb the chair rolls off, m (e.g. 0.05, 0.10, "
                                   "0.15)", "m", help="e.g. 0.05, 0.10, 0.15", gt=0, le=0.3)

    def road(self) -> RoadCurb:
        return RoadCurb(self.curb_start, self.curb_height, CURB_RAMP)

    def title(self) -> str:
        return f"curb {100 * self.curb_height:g} cm"


AnyScenario = Annotated[Scenario, _DeclaredKinds()]


def _adapter() -> TypeAdapter:
    if not _ADAPTERS:
        _ADAPTERS.append(TypeAdapter(AnyScenario))
    return _ADAPTERS[0]


def scenario_schema() -> dict[str, Any]:
    """The JSON schema of AnyScenario: each kind's fields, defaults, bounds, labels, units and flags."""
    return _adapter().json_schema()


def write_schema(path: Path = SCHEMA_FILE) -> None:
    path.write_text(json.dumps(scenario_schema(), indent=1, ensure_ascii=False) + "\n")


if __name__ == "__main__":
    write_schema()
