"""One design, accurately: scipy's solve_ivp on the closed-form equations.

The state is y, v (eight values) and the running integrals of the squares of
metrics.MEAN_SQUARES (each scaled to order one), so f_1..f_3 and the metrics of
metrics.py are continuous-time RMS values under the integrator's own error control
rather than sums over samples. Lift-off and touch-down of each tyre are
located by solve_ivp's event detection. Time histories are taken from the dense
output at `sample_rate` and every derived quantity is recomputed from the state
there (z''_S from M^-1 q, never by differencing samples). The right-hand side
calls the numba-compiled twin of model.py's closed form (compiled.py).

`SimulationRequest` is the request of one simulation (request.py): the CLI, the API and the
worker build it, and `run()` simulates it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from . import model, pitch_model
from .fields import SIMULATION, START_OPTIONS
from .metrics import (MEAN_SQUARES, Instant, StaticState, Statistics, comfort_note, mean_squares, metrics,
                      static_state, weighted_statistics)
from .model import L0, USER_MASS, ParameterError, Parameters
from .parameters import INDEX, MODEL_PARAMETERS, MODELS
from .objectives import comfort_label, wk_filter
from .request import Request, refuse, refuse_together
from .scenarios import AnyScenario, ParameterName, RandomRoadScenario, Scenario
from . import pitch_generated

STATE_NAMES = ("z", "gamma", "beta", "phi", "zd", "gammad", "betad", "phid")
PITCH_STATE_NAMES = ("z", "theta", "gamma", "beta", "phi", "zd", "thetad", "gammad", "betad", "phid")


class SimulationError(RuntimeError):
    """The integration failed (a diverging design or an impossible state)."""


class SimulationStopped(RuntimeError):
    """The caller's should_stop said stop (a cancelled or deleted job): the run ended early, with no result."""


STOP_CHECK_CALLS = 500  # right-hand-side calls between two should_stop checks (a fraction of a second)


def _stoppable(rhs, should_stop, time_limit: float | None, duration: float):
    """`rhs` asking should_stop (if any) every STOP_CHECK_CALLS calls, SimulationStopped when it says stop, and
    SimulationError once the run has taken more than `time_limit` s of wall time (if any)."""
    calls, deadline = 0, None if time_limit is None else time.monotonic() + time_limit

    def checked(t, x):
        nonlocal calls
        calls += 1
        if calls % STOP_CHECK_CALLS == 0:
            if should_stop is not None and should_stop():
                raise SimulationStopped(f"stopped at t = {t:.4g} s on request")
            if deadline is not None and time.monotonic() > deadline:
                raise SimulationError(f"not finished within its time limit of {time_limit:g} s of wall time: "
                                      f"stopped at t = {t:.4g} s of {duration:g} s")
        return rhs(t, x)
    return checked


@dataclass
class SimulationResult:
    """Time histories and summary figures of one run."""

    params: Parameters
    duration: float
    histories_: dict[str, np.ndarray]
    objectives: dict[str, float]
    equilibrium: dict[str, float] | None
    lift_off: dict[str, list[list[float]]]
    scenario: Scenario | None = None
    stats: dict = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    model_name: str = "paper"

    @property
    def peak_acceleration(self) -> float:
        return float(np.max(np.abs(self.histories_["zdd"])))

    def summary(self) -> dict:
        """JSON-ready figures: objectives, every metric, comfort label, equilibrium, peak acceleration, lift-off."""
        f1w = self.objectives.get("f1w")
        return {
            "model": self.model_name,
            "objectives": dict(self.objectives),
            "metrics": dict(self.metrics),
            "comfort": comfort_label(f1w) if f1w is not None else None,
            "comfort_note": comfort_note(self.metrics),
            "equilibrium": self.equilibrium,
            "peak_acceleration": self.peak_acceleration,
            "lift_off": self.lift_off,
            "parameters": self.params.as_dict(),
            "l_0": model.design_spring_length(self.params),
            "scenario": self.scenario.as_dict() if self.scenario else None,
            "solver": self.stats,
        }

    def histories(self, max_points: int | None = None) -> dict[str, list[float]]:
        """The time histories as lists, thinned to at most `max_points` samples (every k-th)."""
        n = len(self.histories_["t"])
        step = 1 if not max_points or max_points >= n else int(np.ceil(n / max_points))
        return {k: v[::step].tolist() for k, v in self.histories_.items()}


def initial_state(params: Parameters, excitation, start: str = "equilibrium", model_name: str = "paper"):
    """(x0, equilibrium or None) for a start of START_OPTIONS."""
    if start not in START_OPTIONS:
        raise ValueError(f"start must be one of {', '.join(START_OPTIONS)}, got {start!r}")
    if model_name == "pitch":
        return pitch_initial_state(params, excitation, start)
    if start == "zero":
        return np.zeros(8), None
    eq = model.equilibrium(params, excitation.inputs_at_start, start == "rest")
    return np.array([eq.z, eq.gamma, 0, eq.phi, 0, 0, 0, 0], dtype=float), eq.as_dict()


def pitch_initial_state(params: Parameters, excitation, start: str = "equilibrium"):
    """(x0, equilibrium or None) of the pitch model; its slips vanish at rest, so "rest" is "equilibrium"."""
    if start == "zero":
        return np.zeros(10), None
    eq = pitch_model.equilibrium(params, excitation.inputs_at_start)
    return np.array([eq.z, eq.theta, eq.gamma] + [0.0] * 7), eq.as_dict()


def _damped(p) -> bool:
    """Whether a tyre has a damper, which reads the road's rates (else they are not computed: time)."""
    return bool(p[INDEX["d_zf"]] > 0 or p[INDEX["d_zr"]] > 0)


def _pitch_inputs(t, x, excitation, p, damped: bool, kinematics=None, wheelbase_rate=None):
    """(U_f, U_r, U_f', U_r') at time t in state x of the pitch model (the rates only with tyre dampers)."""
    from . import compiled  # numba only where it runs: start-up time (docs/performance.md "Start-up")

    kinematics = kinematics or compiled.pitch_kinematics
    wheelbase = kinematics(x[0], x[1], x[2], p)[0]
    u_f, u_r = excitation.inputs(t, wheelbase)
    if not damped:
        return u_f, u_r, 0.0 * u_f, 0.0 * u_r
    rate = (wheelbase_rate or compiled.pitch_wheelbase_rate)(x[0], x[1], x[2], x[5], x[6], x[7], p)
    ud_f, ud_r = excitation.rates(t, wheelbase, rate)
    return u_f, u_r, ud_f, ud_r


def _pitch_rhs(excitation, p, static: StaticState):
    """The pitch model's motion and its integrated squares (metrics.mean_squares("pitch"), scaled to order one)."""
    from . import compiled  # numba only where it runs: start-up time (docs/performance.md "Start-up")

    damped, squares = _damped(p), mean_squares("pitch")

    def rhs(t, x):
        u = _pitch_inputs(t, x, excitation, p, damped)
        _, acc, (F_zf, F_zr, _, _), length, _, seat = compiled.pitch_response(*x[:10], *u, p)
        now = Instant(seat, F_zf, F_zr, length, p[L0], static.F_zf, static.F_zr, static.length, acc[1])
        return [*x[5:10], *acc, *[(m.quantity(now) / m.scale) ** 2 for m in squares]]
    return rhs


def _pitch_events(excitation, p):
    from . import compiled  # numba only where it runs: start-up time (docs/performance.md "Start-up")

    def gaps(t, x):
        u_f, u_r, _, _ = _pitch_inputs(t, x, excitation, p, False)
        return compiled.pitch_tyre_gaps(x[0], x[1], x[2], u_f, u_r, p)

    def front(t, x):
        return gaps(t, x)[0]

    def rear(t, x):
        return gaps(t, x)[1]
    return [front, rear]


def pitch_histories(t, states, excitation, p) -> dict[str, np.ndarray]:
    """Every output channel of the pitch model, recomputed from the states (10 x n) at times t."""
    u = _pitch_inputs(t, states, excitation, p, _damped(p), pitch_generated.kinematics, pitch_generated.wheelbase_rate)
    u = [np.broadcast_to(v, t.shape) for v in u]
    _, acc, (F_zf, F_zr, F_xf, F_xr), length, tension, seat = pitch_generated.response(*states, *u, p)  # type: ignore[call-arg]  # 10 state rows (python/mypy#14648)
    out = {"t": t} | dict(zip(PITCH_STATE_NAMES, states))
    out |= {"zdd": seat, "thetadd": acc[1], "gammadd": acc[2], "F_zf": F_zf, "F_zr": F_zr, "F_xf": F_xf,
            "F_xr": F_xr, "spring_length": length, "spring_deformation": length - p[L0], "spring_force": tension,
            "U_f": u[0], "U_r": u[1]}
    return out


def _contacts(x, t, excitation, p):
    """r0 - r_s of each tyre (> 0 while it touches the road)."""
    u_f, u_r = excitation.inputs(t, model.wheelbase(x[1], p))
    r_sf, r_sr = model.loaded_radii(x[0], np.sin(x[1]), u_f, u_r, p)
    return p[model.R0_F] - r_sf, p[model.R0_R] - r_sr


def _paper_inputs(t, x, excitation, p, damped: bool):
    """(U_f, U_r, U_f', U_r') at time t in state x of the paper model (the rates only with tyre dampers)."""
    wheelbase = model.wheelbase(x[1], p)
    u_f, u_r = excitation.inputs(t, wheelbase)
    if not damped:
        return u_f, u_r, 0.0, 0.0
    ud_f, ud_r = excitation.rates(t, wheelbase, -p[model.D] * np.sin(x[1]) * x[5])
    return u_f, u_r, ud_f, ud_r


def _rhs(excitation, p, static: StaticState):
    """The motion and the integrated squares of metrics.mean_squares("paper") (scaled to order one)."""
    from . import compiled  # numba only where it runs: start-up time (docs/performance.md "Start-up")

    damped, squares = _damped(p), mean_squares("paper")

    def rhs(t, x):
        u_f, u_r, ud_f, ud_r = _paper_inputs(t, x, excitation, p, damped)
        _, acc, (F_zf, F_zr, _, _), length, _ = compiled.response(*x[:8], u_f, u_r, p, ud_f, ud_r)
        now = Instant(acc[0], F_zf, F_zr, length, p[L0], static.F_zf, static.F_zr, static.length, 0.0)
        return [*x[4:8], *acc, *[(m.quantity(now) / m.scale) ** 2 for m in squares]]
    return rhs


def _events(excitation, p):
    def front(t, x):
        return _contacts(x, t, excitation, p)[0]

    def rear(t, x):
        return _contacts(x, t, excitation, p)[1]
    return [front, rear]


def _lift_off_intervals(in_contact_at_start: bool, crossings, directions, duration) -> list[list[float]]:
    """[[t_off, t_on], ...] from the event times; a tyre still up at the end lands at `duration`."""
    intervals, off = [], None if in_contact_at_start else 0.0
    for t, direction in zip(crossings, directions):
        if direction < 0 and off is None:
            off = float(t)
        elif direction > 0 and off is not None:
            intervals.append([off, float(t)])
            off = None
    if off is not None:
        intervals.append([off, float(duration)])
    return intervals


def derived_histories(t, states, excitation, p) -> dict[str, np.ndarray]:
    """Every output channel, recomputed from the states (8 x n) at times t."""
    u_f, u_r, ud_f, ud_r = (np.broadcast_to(u, t.shape) for u in _paper_inputs(t, states, excitation, p, _damped(p)))
    _, acc, (F_zf, F_zr, F_xf, F_xr), length, tension = model.response(*states, u_f, u_r, p, ud_f, ud_r)  # type: ignore[call-arg]  # 8 state rows; mypy cannot count them (python/mypy#14648)
    out = {"t": t} | dict(zip(STATE_NAMES, states))
    out |= {"zdd": acc[0], "gammadd": acc[1], "F_zf": F_zf, "F_zr": F_zr, "F_xf": F_xf, "F_xr": F_xr,
            "spring_length": length, "spring_deformation": length - p[L0], "spring_force": tension,
            "U_f": u_f, "U_r": u_r}
    return out


def simulate(params: Parameters, excitation, duration: float, *, start: str = "equilibrium",
             initial=None, rtol: float = 1e-9, atol: float = 1e-10, method: str = "DOP853",
             sample_rate: float = 1000.0, weighted: bool = True, scenario: Scenario | None = None,
             model_name: str = "paper", should_stop=None, time_limit: float | None = None) -> SimulationResult:
    """Simulate one design of `model_name` (MODELS) over `duration` seconds; `initial` (the model's
    8 or 10 state values) overrides `start`.

    `should_stop`, a callable, is asked every STOP_CHECK_CALLS right-hand-side calls: True ends the run
    with SimulationStopped (a service's cancel). `time_limit` (s of wall time): a run that takes longer ends
    with SimulationError (a service's worker is then free again).
    """
    from scipy.integrate import solve_ivp  # here, not at the top: start-up time (docs/performance.md "Start-up")

    pitch = model_name == "pitch"
    x0, eq = (initial_state(params, excitation, start, model_name) if initial is None
              else (np.asarray(initial, float), None))
    n = len(x0)
    p = pitch_model.vector(params, x0[:3]) if pitch else model.vector(params)
    static = static_state(params, model_name)
    events = _pitch_events(excitation, p) if pitch else _events(excitation, p)
    rhs = _pitch_rhs(excitation, p, static) if pitch else _rhs(excitation, p, static)
    if should_stop is not None or time_limit is not None:
        rhs = _stoppable(rhs, should_stop, time_limit, duration)
    sol = solve_ivp(rhs, (0.0, duration), np.concatenate([x0, np.zeros(len(mean_squares(model_name)))]),
                    method=method, rtol=rtol, atol=atol, dense_output=True, events=events)
    if sol.status != 0 or not np.all(np.isfinite(sol.y[:, -1])):
        raise SimulationError(f"integration failed at t = {sol.t[-1]:.4g} s: {sol.message}")
    t = np.linspace(0.0, duration, int(round(duration * sample_rate)) + 1)
    hist = (pitch_histories if pitch else derived_histories)(t, sol.sol(t)[:n], excitation, p)
    contact0 = [event(0.0, x0) for event in events]
    lift_off = {
        name: _lift_off_intervals(contact0[i] > 0, sol.t_events[i], np.sign(_event_slopes(sol, i, events[i])), duration)
        for i, name in enumerate(("front", "rear"))
    }
    values = metrics(_run_statistics(sol.y[n:, -1] / duration, hist, lift_off, static, duration, sample_rate,
                                     weighted, model_name), static)
    objectives: dict[str, float] = {name: values[name] for name in ("f1", "f2", "f3", "f1w") if name in values}
    stats = {"method": method, "rtol": rtol, "atol": atol, "nfev": int(sol.nfev), "steps": int(len(sol.t) - 1)}
    return SimulationResult(params, duration, hist, objectives, eq, lift_off, scenario, stats, values, model_name)


def _run_statistics(mean_square_values, hist, lift_off, static: StaticState, duration, sample_rate, weighted,
                    model_name: str = "paper") -> Statistics:
    """The statistics of an accurate run: integrated squares, exact lift-off times, peaks of the samples
    (the mean squares the model does not integrate are 0, as its pitch peak in the paper model)."""
    stats = {m.name: 0.0 for m in MEAN_SQUARES}
    # The integral of a square that stays at zero can end a round-off below it, whose root is NaN.
    stats |= {m.name: float(np.maximum(value, 0.0)) * m.scale**2
              for m, value in zip(mean_squares(model_name), mean_square_values)}
    off = {name: sum(b - a for a, b in spans) / duration for name, spans in lift_off.items()}
    stats |= {"liftoff_f": off["front"], "liftoff_r": off["rear"],
              "peak_acc": float(np.max(np.abs(hist["zdd"]))),
              "travel_peak": float(np.max(np.abs(hist["spring_length"] - static.length)))}
    dt = 1.0 / sample_rate
    stats["pitch_peak"] = float(np.max(np.abs(hist["theta"] - static.theta))) if "theta" in hist else 0.0
    return stats | weighted_statistics(wk_filter(hist["zdd"], dt), dt) if weighted else stats


def _event_slopes(sol, i, event, h=1e-7):
    """The sign of each crossing's slope: > 0 touch-down (contact growing), < 0 lift-off."""
    return [event(t + h, sol.sol(t + h)) - event(t - h, sol.sol(t - h)) for t in sol.t_events[i]]


def chair_parameters(scenario: Scenario, overrides: dict[str, float] | None = None,
                     fixed: dict[str, float] | None = None) -> Parameters:
    """The paper's chair for this scenario (its m_s) with a study's fixed parameters and overrides, before the user
    boards (Scenario.chair)."""
    return scenario.chair(overrides, fixed)


def user_on_board(params: Parameters, mass: float, model_name: str = "paper") -> Parameters:
    """The chair carrying a user of `mass` kg: added to m_s in the paper model, to the seated body m_u in the pitch model."""
    if mass <= 0:
        return params
    name = "m_u" if model_name == "pitch" else "m_s"
    return params.replace(**{name: getattr(params, name) + mass})


def scenario_parameters(scenario: Scenario, overrides: dict[str, float] | None = None,
                        user_mass: bool = False, model_name: str = "paper") -> Parameters:
    """The chair of `chair_parameters` with the scenario's user_mass_kg on board, plus the paper's 80 kg on request."""
    params = user_on_board(chair_parameters(scenario, overrides), scenario.user_mass_kg, model_name)
    return user_on_board(params, USER_MASS, model_name) if user_mass else params


def simulate_design(scenario: Scenario, overrides: dict[str, float] | None = None, user_mass: bool = False,
                    start: str = "equilibrium", weighted: bool = True, model_name: str = "paper",
                    **integrator) -> SimulationResult:
    """Simulate a design (parameter overrides by name) of `model_name` on a named scenario."""
    params = scenario_parameters(scenario, overrides, user_mass, model_name)
    return simulate(params, scenario.excitation(), scenario.run_time, start=start, weighted=weighted,
                    scenario=scenario, model_name=model_name, **integrator)


ONE_USER = (f"adds the paper's {USER_MASS:g} kg user: give it or the scenario's user_mass_kg, not both")


def no_equilibrium(params: Parameters, scenario: Scenario, start: str = "equilibrium", model_name: str = "paper"
                   ) -> str | None:
    """Why a run of `params` on `scenario` cannot start (no static equilibrium), or None if it can.

    The same equilibria as `simulate` needs: the start's (on the road at t = 0) and the level-ground
    reference of the dynamic metrics.
    """
    try:
        initial_state(params, scenario.excitation(), start, model_name)
        static_state(params, model_name)
    except ParameterError as err:  # model.equilibrium: the solver found no rest state
        return err.reason
    except ValueError as err:  # model.solve_spring_length: no spring length meets the design condition
        return str(err)
    return None


START_NAMES = tuple(START_OPTIONS)
StartOption = Literal[START_NAMES]  # type: ignore[valid-type]
MODEL_NAMES = tuple(MODELS)
ModelName = Literal[MODEL_NAMES]  # type: ignore[valid-type]


def lacking(model_name: str, names) -> str | None:
    """The first of `names` that the model `model_name` does not read, or None."""
    return next((name for name in names if name not in MODEL_PARAMETERS[model_name]), None)


def lacks_message(model_name: str, name: str) -> str:
    return (f"the {model_name} model has no parameter {name}; it is one of the pitch model's "
            "(MODEL.md §12): choose model pitch")


class SimulationRequest(Request):
    """One design, the paper's chair for the scenario with some parameters overridden, on one scenario."""

    # Defaults, bounds and descriptions: fields.SIMULATION (the command line's help reads them too).
    scenario: AnyScenario = Field(default_factory=RandomRoadScenario, **SIMULATION["scenario"])
    overrides: dict[ParameterName, float] = Field(default_factory=dict, **SIMULATION["overrides"])
    user_mass: bool = Field(**SIMULATION["user_mass"])
    start: StartOption = Field(**SIMULATION["start"])
    weighted: bool = Field(**SIMULATION["weighted"])
    model: ModelName = Field(**SIMULATION["model"])

    @model_validator(mode="after")
    def _the_models_parameters(self) -> "SimulationRequest":
        name = lacking(self.model, self.overrides)
        if name is not None:
            refuse(("overrides", name), lacks_message(self.model, name), self.overrides[name])
        name = lacking(self.model, self.scenario.overrides)
        if name is not None:
            refuse(("scenario", "overrides", name), lacks_message(self.model, name), self.scenario.overrides[name])
        return self

    @model_validator(mode="after")
    def _one_user(self) -> "SimulationRequest":
        if self.user_mass and self.scenario.user_mass_kg > 0:
            refuse(("user_mass",), ONE_USER, self.user_mass)
        return self

    @model_validator(mode="after")
    def _a_valid_chair(self) -> "SimulationRequest":
        """The overrides must give a valid parameter set (ParameterError names the parameter) that can
        stand still where the run starts: a static equilibrium, judged as the run would (a few ms)."""
        try:
            params = self.parameters()
        except ParameterError as err:
            refuse(("overrides", err.name), err.reason, self.overrides.get(err.name))
        reason = no_equilibrium(params, self.scenario, self.start, self.model)
        if reason is not None:  # the chair without the overrides stands: they are the cause together
            refuse_together("overrides", self.overrides, reason)
        return self

    def parameters(self) -> Parameters:
        """The parameter set this request simulates."""
        return scenario_parameters(self.scenario, self.overrides, self.user_mass, self.model)

    def run(self, **integrator) -> SimulationResult:
        """Simulate the request; `integrator` goes to `simulate` (rtol, atol, method, sample_rate, should_stop,
        time_limit)."""
        return simulate_design(self.scenario, self.overrides, self.user_mass, start=self.start,
                               weighted=self.weighted, model_name=self.model, **integrator)
