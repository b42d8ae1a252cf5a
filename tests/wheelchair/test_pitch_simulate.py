"""The accurate simulator on the pitch model (MODEL.md §12): energy, the lumped user, the request's model field."""

import numpy as np
import pytest
import sympy as sp
from pydantic import ValidationError

from wheelchair import pitch, pitch_model
from wheelchair.parameters import Parameters
from wheelchair.road import ActuatorInputs
from wheelchair.scenarios import Scenario
from wheelchair.simulate import SimulationRequest, simulate, simulate_design

CONSERVATIVE = dict(N_s=0.0, d_xf=0.0, d_xr=0.0, c_xf=0.0, c_xr=0.0, d_zf=0.0, d_zr=0.0)


def energy_function():
    decl = pitch.declaration()
    args = [list(decl.model.y), list(decl.model.z), list(decl.model.inputs), list(pitch.vector_symbols())]
    return sp.lambdify(args, decl.model.energy_kinetic + decl.potential, "numpy")


def test_energy_is_conserved_through_lift_offs():
    """Every damper and the slip springs off: kinetic + gravity + spring + tyre energy stays constant while the
    chair, dropped from y = 0 with a seated user behind S and a pitch rate, bounces off its tyres."""
    chair = Parameters(m_u=80.0, user_x=-0.1, user_z=0.25, **CONSERVATIVE)
    x0 = np.zeros(10)
    x0[6] = 0.8  # theta' (rad/s): the chair rocks as it lands
    result = simulate(chair, ActuatorInputs(), 2.0, initial=x0, rtol=1e-12, atol=1e-13, model_name="pitch",
                      weighted=False)
    h = result.histories_
    assert result.lift_off["front"] and result.lift_off["rear"]  # both tyres leave the road and land again
    states = [h[name] for name in ("z", "theta", "gamma", "beta", "phi")]
    speeds = [h[name] for name in ("zd", "thetad", "gammad", "betad", "phid")]
    p = pitch_model.vector(chair, (0.0, 0.0, 0.0))
    zero = np.zeros_like(h["t"])
    energy = energy_function()(states, speeds, [zero] * 4, list(p))
    assert np.ptp(energy) / np.abs(energy).max() < 1e-8
    damped = simulate(chair.replace(N_s=50.0), ActuatorInputs(), 2.0, initial=x0, rtol=1e-12, atol=1e-13,
                      model_name="pitch", weighted=False).histories_
    damped_energy = energy_function()([damped[n] for n in ("z", "theta", "gamma", "beta", "phi")],
                                      [damped[n] for n in ("zd", "thetad", "gammad", "betad", "phid")],
                                      [zero] * 4, list(p))
    assert damped_energy[-1] < damped_energy[0] - 1.0  # the check can fail: a damper takes energy out


def test_the_user_at_s_is_the_lumped_chair():
    """User at S with k_u = k_s against m_s + m_u with Theta = (m_s + m_u) k_s^2: the same run."""
    road = Scenario(kind="random", duration=2.0)
    seated = simulate_design(road, {"m_u": 80.0}, model_name="pitch")
    lumped = simulate_design(road, {"m_s": 130.0}, model_name="pitch")
    # The two starts agree to round-off (2e-16); DOP853 at rtol 1e-9, its steps and lift-off events, carries
    # that to a few 1e-9 of f1 (3e-9 with the compiled Newton steps, 4e-10 with LAPACK's): its own accuracy.
    # A user inertia 1 % off moves f1 by 2e-4, a seat 1 mm behind S by 8e-4.
    for name, value in seated.metrics.items():
        assert value == pytest.approx(lumped.metrics[name], rel=1e-8, abs=1e-9), name
    for name, value in seated.equilibrium.items():
        assert value == pytest.approx(lumped.equilibrium[name], rel=1e-12, abs=1e-15), name


def test_the_paper_model_has_no_pitch():
    result = simulate_design(Scenario(kind="step", duration=2.0))
    assert result.metrics["pitch_acc_rms"] == 0.0 and result.metrics["pitch_peak"] == 0.0
    assert "theta" not in result.equilibrium and result.summary()["model"] == "paper"


def test_a_pitch_run_reports_its_pitch():
    result = SimulationRequest(model="pitch", scenario=Scenario(kind="bump"), overrides={"d_zf": 150.0, "d_zr": 150.0}).run()
    summary = result.summary()
    assert summary["model"] == "pitch" and summary["equilibrium"]["theta"] < 0  # the bump case's 130 kg sits at S
    assert summary["metrics"]["pitch_acc_rms"] > 0.1 and summary["metrics"]["pitch_peak"] > 1e-3
    h = result.histories_
    assert summary["metrics"]["pitch_peak"] == pytest.approx(np.max(np.abs(h["theta"] - h["theta"][0])), rel=1e-9)
    assert {"theta", "thetad", "thetadd"} <= set(h)


@pytest.mark.parametrize("name", ["k_s", "k_u", "user_x", "user_z", "m_u"])
def test_the_paper_model_refuses_the_pitch_parameters(name):
    with pytest.raises(ValidationError) as err:
        SimulationRequest(overrides={name: 0.1})
    (error,) = err.value.errors()
    assert error["loc"] == ("overrides", name) and "model pitch" in error["msg"]
    assert SimulationRequest(model="pitch", overrides={name: 0.1}).model == "pitch"


def test_an_unknown_model_is_refused_at_its_field():
    with pytest.raises(ValidationError) as err:
        SimulationRequest(model="quarter")
    assert err.value.errors()[0]["loc"] == ("model",)


def test_a_spring_that_never_moves_has_a_zero_rms_not_nan():
    """From a search over random overrides: with a 6.5 mm rear tyre the spring stays at its static length, and its
    integrated square ended a round-off below zero, whose root was NaN."""
    request = SimulationRequest(model="pitch", overrides={"r0_r": 0.0065097706291447795},
                                scenario={"kind": "step", "duration": 0.5})
    metrics = request.run().summary()["metrics"]
    assert all(np.isfinite(value) for value in metrics.values()), metrics
    assert 0.0 <= metrics["travel_rms"] < 1e-9
