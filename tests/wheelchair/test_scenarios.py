"""Scenarios of issue 10: one road period, the curb descent, the user's mass per scenario; a class per kind (17)."""
import json

import numpy as np
import pytest
from pydantic import ValidationError

from wheelchair.batch import BatchEvaluator
from wheelchair.parameters import USER_MASS
from wheelchair.road import RoadCurb, RoadExcitation
from wheelchair.scenarios import SCHEMA_FILE, CurbScenario, RandomRoadScenario, Scenario, StepScenario, scenario_schema
from wheelchair.simulate import SimulationRequest, scenario_parameters, simulate_design


def test_a_random_road_without_a_duration_runs_one_period():
    road = Scenario()
    period = 2 * np.pi * (200 - 1) / (32.83 - 0.05)  # 2 pi / dOmega, m (MODEL.md §11)
    assert road.run_time == pytest.approx(period / (8 / 3.6), rel=1e-12) == pytest.approx(17.165, abs=5e-4)
    assert Scenario(speed_kmh=4).run_time == pytest.approx(2 * road.run_time, rel=1e-12)
    assert Scenario(n_sines=400).run_time == pytest.approx(399 / 199 * road.run_time, rel=1e-12)
    assert Scenario(duration=5.0).run_time == 5.0 and Scenario(kind="curb").run_time == 3.0


def test_a_period_beyond_the_longest_run_asks_for_a_duration():
    with pytest.raises(ValidationError) as err:
        Scenario(speed_kmh=0.2)  # 686 s
    assert err.value.errors()[0]["loc"] == ("duration",) and "give a duration" in err.value.errors()[0]["msg"]
    assert Scenario(speed_kmh=0.2, duration=10.0).run_time == 10.0


@pytest.mark.parametrize("scenario", [Scenario(), Scenario(kind="curb", curb_height=0.1), Scenario(duration=2.0),
                                      Scenario(kind="bump", name="rig", user_mass_kg=12.5)])
def test_a_scenario_with_its_run_time_reads_back(scenario):
    assert Scenario.model_validate(scenario.as_dict()) == scenario


def test_a_record_from_before_one_period_roads_reads_as_it_ran():
    """as_dict of a random road without a duration wrote run_time 5.0 before issue 10: it ran 5 s."""
    old = {"kind": "random", "duration": None, "run_time": 5.0}
    assert Scenario.model_validate(old) == Scenario(duration=5.0)
    with pytest.raises(ValidationError) as err:
        Scenario.model_validate({"kind": "random", "duration": None, "run_time": 7.0})
    assert err.value.errors()[0]["loc"] == ("run_time",)


def test_the_curb_descent_drops_the_road_at_the_kerb():
    scenario = Scenario(kind="curb", curb_start=0.8, curb_height=0.1, speed_kmh=7.2)
    excitation = scenario.excitation()
    assert isinstance(excitation, RoadExcitation) and excitation.profile == RoadCurb(0.8, 0.1, 0.005)
    t = np.array([0.0, 0.39, 0.41, 1.0])  # 2 m/s: the front tyre reaches the kerb at 0.4 s
    front, rear = excitation.inputs(t, 0.5)
    assert front.tolist() == [0.0, 0.0, -0.1, -0.1]
    assert rear.tolist() == [0.0, 0.0, 0.0, -0.1]  # the rear follows a wheelbase (0.5 m, 0.25 s) later


def test_rolling_off_a_kerb_lifts_the_tyres_and_the_batch_agrees():
    scenario = Scenario(kind="curb", curb_height=0.1, duration=2.0)
    accurate = simulate_design(scenario)
    assert accurate.metrics["liftoff_f"] > 0.05 and accurate.metrics["liftoff_r"] > 0.05
    spans = accurate.lift_off["front"]
    assert spans[0][0] == pytest.approx(1.0 / (8 / 3.6), abs=0.02)  # off the road at the kerb's edge
    fast = BatchEvaluator(scenario.excitation(), scenario.run_time).evaluate([scenario_parameters(scenario)]).F
    for name in ("f1", "f2", "f3"):
        assert fast[name][0] == pytest.approx(accurate.metrics[name], rel=0.01), name


def test_the_users_mass_of_a_scenario_rides_on_the_sprung_mass():
    assert scenario_parameters(Scenario(user_mass_kg=95.5)).m_s == 50.0 + 95.5
    assert scenario_parameters(Scenario(user_mass_kg=20), {"m_s": 60.0}).m_s == 80.0
    paper = SimulationRequest(user_mass=True).parameters()
    assert SimulationRequest(scenario=Scenario(user_mass_kg=USER_MASS)).parameters() == paper
    with pytest.raises(ValidationError) as err:
        SimulationRequest(user_mass=True, scenario=Scenario(user_mass_kg=70))
    assert err.value.errors()[0]["loc"] == ("user_mass",)


def test_scenario_labels_name_the_road_by_its_roughness():
    assert Scenario().label() == "paper road" and Scenario(user_mass_kg=80).label() == "paper road, 80 kg"
    assert Scenario(road_class="C").label() == "class C road" and Scenario(road_class="D").label(80.0) == "class D road, 80 kg"
    assert Scenario(phi0=2e-5).label() == "road of Φ0 = 2e-05"
    assert Scenario(kind="curb", curb_height=0.15).label() == "curb 15 cm"
    assert Scenario(kind="road_bump").label(80.0) == "road bump, 80 kg" and Scenario(kind="step").label() == "step"


def test_the_command_line_reads_todays_scenario_schema():
    """cli.py builds its scenario flags from this file (no pydantic at start-up): `make schema` writes it."""
    assert json.loads(SCHEMA_FILE.read_text()) == scenario_schema(), "the kinds changed: run `make schema`"


def test_a_scenario_is_its_kinds_class_and_owns_its_fields():
    assert type(Scenario(kind="curb", curb_height=0.1)) is CurbScenario and type(Scenario()) is RandomRoadScenario
    assert Scenario.model_validate({"kind": "step"}) == StepScenario() and isinstance(StepScenario(), Scenario)
    assert set(CurbScenario.model_fields) == {"kind", "name", "duration", "user_mass_kg", "speed_kmh", "curb_start",
                                              "curb_height"}
    assert StepScenario().model_dump(mode="json") == {"kind": "step", "name": None, "duration": None, "user_mass_kg": 0.0,
                                                      "step_time": 1.5, "step_height": 0.05}
    assert (StepScenario.time_step, RandomRoadScenario.time_step) == (2.5e-3, 5e-3)
    with pytest.raises(ValidationError) as err:
        Scenario(kind="ramp")
    assert err.value.errors()[0]["loc"] == ("kind",)
    with pytest.raises(ValidationError) as err:
        SimulationRequest(scenario={"kind": "curb", "curb_height": 0.5})  # at the field, not under the kind's tag
    assert err.value.errors()[0]["loc"] == ("scenario", "curb_height")


def test_the_flat_shape_stored_before_kinds_reads_as_its_kind():
    """Before issue 17 a stored scenario held every kind's fields; another kind's field is dropped on reading."""
    flat = {"kind": "step", "road_class": None, "phi0": None, "speed_kmh": 12, "duration": None, "road_seed": 0,
            "n_sines": 200, "bump_start": 1.0, "bump_length": 0.5, "bump_height": 0.02, "step_time": 1.0,
            "step_height": 0.05, "pulse_time": 0.25, "pulse_height": 0.02, "curb_start": 1.0, "curb_height": 0.05,
            "user_mass_kg": 0.0, "run_time": 3.0}
    assert Scenario.model_validate(flat) == StepScenario(step_time=1.0)
    with pytest.raises(ValidationError):
        Scenario.model_validate({"kind": "step", "no_such_field": 1})


def test_a_road_named_by_its_band_in_hz_follows_the_speed():
    slow, fast = (Scenario(kind="random", road_class="C", band_hz="0.5,20", speed_kmh=v) for v in (4, 12))
    for road in (slow, fast):  # Omega = 2 pi f / v at each speed: the same band in time
        omega = road.road().omega
        np.testing.assert_allclose(omega[[0, -1]] * road.speed / (2 * np.pi), [0.5, 20])
    assert slow.run_time == fast.run_time == pytest.approx(199 / 19.5)  # one period, (N - 1) / (f_high - f_low)
    assert slow.label() == "class C road 0.5-20 Hz"
    paper = RandomRoadScenario()  # unset: the paper's Tab. 6 at any speed, bit for bit
    assert (paper.road().omega_min, paper.road().omega_max) == (0.05, 32.83)
    np.testing.assert_array_equal(paper.road().amplitude, RandomRoadScenario(band_hz=None).road().amplitude)


@pytest.mark.parametrize("band", [[20, 0.5], [0, 20], [1, 80], "1"])
def test_a_band_out_of_order_or_range_is_refused_at_its_field(band):
    with pytest.raises(ValidationError) as info:
        Scenario(kind="random", band_hz=band)
    assert info.value.errors()[0]["loc"][0] == "band_hz"
