"""A run of `optimise` as plain data: the checkpoint, UTF-8 JSON that `Checkpoint.parse` validates
field by field before anything is built from it (optimise.py's docstring, "Checkpoints").

What pymoo keeps internally (the termination criteria's windows, the counters, the Generator) is
read and written by nsga2.py's functions; this module only gives it a strict shape.
"""
import base64
import math
from typing import Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    NonNegativeFloat,
    NonNegativeInt,
    PositiveInt,
    PrivateAttr,
    ValidationError,
    model_validator,
)

from .ga import GASettings
from .nsga2 import Individuals, criterion_state, forced, next_generation, random_state, restore, restore_criterion

CHECKPOINT_FORMAT: Literal["wheelchair.optimise"] = "wheelchair.optimise"
CHECKPOINT_VERSION: Literal[3] = 3  # 3 added n_constr; a version 2 checkpoint reads as n_constr = 0


class CheckpointError(ValueError):
    """A checkpoint that is not one of ours, or not of the run it is resumed into."""


class _Plain(BaseModel):
    """Strict plain data: unknown fields are refused, infinities written as strings."""

    model_config = ConfigDict(extra="forbid", ser_json_inf_nan="strings")


_Dtype = Literal["<f8", "<i8", "|b1"]
_DTYPES: dict[str, _Dtype] = {"f": "<f8", "i": "<i8", "b": "|b1"}


class _Array(_Plain):
    """A numpy array: dtype, shape and its little-endian bytes in base64."""

    dtype: _Dtype
    shape: list[NonNegativeInt]
    data: str
    _value: np.ndarray = PrivateAttr()

    @classmethod
    def of(cls, array) -> "_Array":
        array = np.asarray(array)
        dtype = _DTYPES[array.dtype.kind]
        return cls(dtype=dtype, shape=list(array.shape),
                   data=base64.b64encode(array.astype(dtype).tobytes()).decode("ascii"))

    @model_validator(mode="after")
    def _decode(self):
        raw = base64.b64decode(self.data, validate=True)
        if len(raw) != math.prod(self.shape) * np.dtype(self.dtype).itemsize:
            raise ValueError("array data does not match its shape")
        self._value = np.frombuffer(raw, self.dtype).reshape(self.shape).astype(self.dtype[1:])
        return self

    @property
    def value(self) -> np.ndarray:
        return self._value.copy()


def _array(value):
    return None if value is None else _Array.of(value)


def _value(array):
    return None if array is None else array.value


class _SpaceData(_Plain):
    """What MultiObjectiveSpaceTermination keeps of the previous front."""

    ideal: _Array | None
    nadir: _Array | None
    F: _Array
    feas: bool


class _Criterion(_Plain):
    """The mutable state of one pymoo termination criterion (nsga2.criterion_state); its structure
    comes from the settings."""

    perc: float
    force: bool
    counter: NonNegativeInt | None = None  # DeltaToleranceTermination: data of the previous update
    data: _Array | _SpaceData | float | None = None
    history: list[float] | None = None  # RobustTermination: its sliding window, and the criterion
    inner: "_Criterion | None" = None
    criteria: list["_Criterion"] | None = None  # DefaultTermination's criteria

    @classmethod
    def capture(cls, t, forced: bool = False) -> "_Criterion":
        """The state of criterion t; `forced`: the algorithm forced its end (the run's flag, not t's)."""
        state = cls.of(criterion_state(t))
        state.force = state.force or forced
        return state

    @classmethod
    def of(cls, state: dict) -> "_Criterion":
        inner, criteria = state.get("inner"), state.get("criteria")
        return cls(perc=state["perc"], force=state["force"], counter=state.get("counter"),
                   data=cls._plain(state.get("data")), history=state.get("history"),
                   inner=None if inner is None else cls.of(inner),
                   criteria=None if criteria is None else [cls.of(c) for c in criteria])

    @staticmethod
    def _plain(data):
        if isinstance(data, dict):
            return _SpaceData(ideal=_array(data["ideal"]), nadir=_array(data["nadir"]),
                              F=_Array.of(data["F"]), feas=bool(data["feas"]))
        return _array(data) if isinstance(data, np.ndarray) else data

    def restore(self, t) -> None:
        restore_criterion(t, self.state())

    def state(self) -> dict:
        """nsga2.criterion_state's values, live again."""
        return {"perc": self.perc, "force": self.force, "counter": self.counter, "data": self._live(self.data),
                "history": self.history, "inner": None if self.inner is None else self.inner.state(),
                "criteria": None if self.criteria is None else [c.state() for c in self.criteria]}

    @staticmethod
    def _live(data):
        if isinstance(data, _SpaceData):
            return dict(ideal=_value(data.ideal), nadir=_value(data.nadir), F=data.F.value, feas=data.feas)
        if isinstance(data, _Array):
            return data.value
        return None if data is None else np.float64(data)  # what pymoo's CV.min() returns


class _PCG64(_Plain):
    """numpy's `Generator.bit_generator.state` for PCG64, the default_rng that pymoo uses."""

    bit_generator: Literal["PCG64"]
    state: dict[Literal["state", "inc"], int] = Field(min_length=2)
    has_uint32: Literal[0, 1]
    uinteger: int = Field(ge=0, lt=2**32)

    @model_validator(mode="after")
    def _in_range(self):
        if not all(0 <= v < 2**128 for v in self.state.values()):
            raise ValueError("PCG64 state out of range")
        return self


class _Population(_Plain):
    """NSGA-II's survivors in the unit cube; rank -1 marks an unranked (infeasible) one.

    G has pymoo's columns: the n_constr constraints, or the failure column without them.
    """

    X: _Array
    F: _Array
    G: _Array
    rank: _Array
    crowding: _Array

    def shapes(self, n_var, n_obj, n_constr):
        n = self.X.shape[0] if self.X.shape else 0
        expected = dict(X=("<f8", [n, n_var]), F=("<f8", [n, n_obj]), G=("<f8", [n, max(n_constr, 1)]),
                        rank=("<i8", [n]), crowding=("<f8", [n]))
        for name, (dtype, shape) in expected.items():
            array = getattr(self, name)
            if n == 0 or (array.dtype, array.shape) != (dtype, shape):
                raise ValueError(f"population {name}: expected {dtype} of shape {shape}")


class Checkpoint(_Plain):
    """Everything a resumed run needs, as plain data."""

    format: Literal["wheelchair.optimise"]  # = CHECKPOINT_FORMAT
    version: Literal[2, 3]  # CHECKPOINT_VERSION, or 2: the same without n_constr
    xl: list[float]
    xu: list[float]
    n_obj: PositiveInt
    n_constr: NonNegativeInt = 0
    settings: GASettings  # stored as it is
    n_iter: PositiveInt  # pymoo's counter: the number of the next generation
    n_eval: NonNegativeInt
    random_state: _PCG64
    population: _Population
    termination: _Criterion
    ref_point: list[float] | None
    hypervolume: list[float]
    elapsed: NonNegativeFloat

    @model_validator(mode="after")
    def _consistent(self):
        self.population.shapes(len(self.xl), self.n_obj, self.n_constr)
        if len(self.xu) != len(self.xl) or len(self.hypervolume) != self.n_iter - 1:
            raise ValueError("bounds or hypervolumes do not match the population")
        if self.ref_point is not None and len(self.ref_point) != self.n_obj:
            raise ValueError("reference point does not match the objectives")
        return self

    @classmethod
    def parse(cls, state: bytes) -> "Checkpoint":
        """Validate `state` as JSON of this shape; nothing in it is executed."""
        try:
            return cls.model_validate_json(state)
        except ValidationError as err:
            first = err.errors()[0]
            where = ".".join(str(part) for part in first["loc"])
            raise ValueError(f"not a checkpoint of this optimiser (version {CHECKPOINT_VERSION}): "
                             f"{where + ': ' if where else ''}{first['msg']}") from None

    @classmethod
    def capture(cls, run, elapsed) -> "Checkpoint":
        algorithm, problem = run.algorithm, run.algorithm.problem
        pop = algorithm.pop
        population = _Population(X=_Array.of(pop.X), F=_Array.of(pop.F), G=_Array.of(pop.G),
                                 rank=_Array.of(pop.rank), crowding=_Array.of(pop.crowding))
        return cls(format=CHECKPOINT_FORMAT, version=CHECKPOINT_VERSION,
                   xl=problem.lower.tolist(), xu=problem.upper.tolist(), n_obj=problem.n_obj,
                   n_constr=problem.n_user_constr, settings=run.settings, n_iter=next_generation(algorithm),
                   n_eval=algorithm.evaluator.n_eval,
                   random_state=random_state(algorithm), population=population,
                   termination=_Criterion.capture(run.termination, forced(algorithm)),
                   ref_point=None if run.ref_point is None else run.ref_point.tolist(),
                   hypervolume=run.hypervolume, elapsed=elapsed)

    def restore(self, algorithm) -> None:
        """Put the saved state into `algorithm`, freshly built from the same settings."""
        p = self.population
        restore(algorithm, Individuals(p.X.value, p.F.value, p.G.value, p.rank.value, p.crowding.value),
                self.n_iter, self.n_eval, self.random_state.model_dump())
        self.termination.restore(algorithm.termination)
