"""Given designs on a scenario set: metrics, elasticities, flat directions and the robustness matrix."""

import numpy as np
import pytest
from pydantic import ValidationError

from wheelchair.metrics import static_state
from wheelchair.parameters import Parameters
from wheelchair.evaluate import EvaluationRequest, RobustnessMatrix, evaluate
from wheelchair.study import StudyProblem, StudySpec

ROAD = {"kind": "random", "duration": 2.0, "name": "road"}
CURB = {"kind": "curb", "curb_height": 0.05, "user_mass_kg": 80, "name": "curb"}


def test_metrics_are_the_studys_for_the_same_design():
    design = {"K_s": 15_000.0, "N_s": 1_800.0, "c_zf": 95_000.0}
    result = evaluate(EvaluationRequest(designs=[design, {}], scenarios=[ROAD, CURB]))
    spec = StudySpec(variables={name: (0.5 * v, 2 * v) for name, v in design.items()}, scenarios=[ROAD, CURB],
                     objectives=["f1w:mean", "f2d:mean"])
    study = StudyProblem(spec).every_metric(np.array([list(design.values())]))
    for metric, values in study.items():
        np.testing.assert_allclose(result.values[metric][:, 0], values[:, 0], rtol=1e-12, equal_nan=True)
    assert result.values["f1"][1, 1] != result.values["f1"][1, 0]  # the second design is the paper's chair


def test_a_pitch_model_evaluation_is_the_pitch_studys_with_its_fixed_parameters():
    chair = {"theta_c": 0.013, "d_zf": 150.0, "d_zr": 150.0, "user_x": -0.05, "user_z": 0.15}
    design = {"K_s": 30_000.0, "c_zr": 120_000.0, "e": 0.25}
    result = evaluate(EvaluationRequest(designs=[chair | design], scenarios=[ROAD, CURB], model="pitch"))
    spec = StudySpec(variables={name: (0.5 * v, 2 * v) for name, v in design.items()}, scenarios=[ROAD, CURB],
                     objectives=["f1w:mean", "f2d:mean"], model="pitch", parameters=chair)
    study = StudyProblem(spec).every_metric(np.array([list(design.values())]))
    for metric, values in study.items():
        np.testing.assert_allclose(result.values[metric][:, 0], values[:, 0], rtol=1e-12, equal_nan=True)
    assert result.values["pitch_acc_rms"][0, 0] > 0 and result.values["static_pitch"][1, 0] > 0


def test_elasticities_are_central_differences_of_the_metrics():
    request = EvaluationRequest(designs=[{}], scenarios=[ROAD], sensitivity=["K_s", "m_s"], step=0.05)
    result = evaluate(request)
    for name, value in (("K_s", 10_000.0), ("m_s", 50.0)):
        low, high = (evaluate(EvaluationRequest(designs=[{name: value * (1 + s)}], scenarios=[ROAD])) for s in (-0.05, 0.05))
        expected = np.log(high.values["f1"][0, 0] / low.values["f1"][0, 0]) / np.log(1.05 / 0.95)
        assert result.elasticity["f1"][0, 0, request.sensitivity.index(name)] == pytest.approx(expected, rel=1e-9)


def test_the_static_sag_elasticity_is_the_static_solvers():
    """Sag (L0 - l_0, negative: the spring is compressed) from the kernel's equilibria against model.equilibrium's."""
    result = evaluate(EvaluationRequest(designs=[{}], scenarios=[ROAD], sensitivity=["K_s", "c_zr"]))
    for j, name in enumerate(("K_s", "c_zr")):
        low, high = (static_state(Parameters().replace(**{name: getattr(Parameters(), name) * (1 + s)})).sag
                     for s in (-0.05, 0.05))
        expected = np.log(high / low) / np.log(1.05 / 0.95)
        assert result.elasticity["sag"][0, 0, j] == pytest.approx(expected, rel=1e-6)
    assert result.elasticity["sag"][0, 0, 0] < 0  # a stiffer spring sags less
    assert result.elasticity["travel_rms"][0, 0, 0] < 0


def test_a_variable_that_changes_nothing_is_a_flat_direction():
    """The front tyre's spin inertia does not enter the motion while beta stays undisturbed (MODEL.md §3)."""
    result = evaluate(EvaluationRequest(designs=[{}], scenarios=[ROAD], sensitivity=["theta_ft", "K_s"],
                                        flat_metrics=["f1", "f2", "f3"]))
    assert result.flat_directions() == [["theta_ft"]]
    data = result.to_dict()
    assert data["flat_directions"] == [["theta_ft"]]
    assert set(data["sensitivity"]["elasticity"][0]) == {"road", "mean"}


def test_a_matrix_band_in_hz_follows_each_speed():
    roads = RobustnessMatrix(road_seeds=[1], road_classes=["B"], speeds_kmh=[4, 12], curb_heights=[],
                             user_masses_kg=[0], band_hz=(0.5, 20)).scenarios()
    for road in roads:
        assert [omega * road.speed / (2 * np.pi) for omega in road.omega_band] == pytest.approx([0.5, 20.0])
    with pytest.raises(ValidationError) as info:
        RobustnessMatrix(band_hz=(20, 0.5))
    assert info.value.errors()[0]["loc"] == ("band_hz",)


def test_the_matrix_expands_to_named_scenarios():
    matrix = RobustnessMatrix(road_seeds=[1, 2], road_classes=["B", "D"], speeds_kmh=[4, 12], user_masses_kg=[0, 80],
                              curb_heights=[0.1])
    scenarios = matrix.scenarios()
    assert len(scenarios) == 2 * 2 * 2 * 2 + 2 * 2
    assert scenarios[0].name == "class B, 4 km/h, 0 kg, seed 1" and scenarios[0].road_class == "B"
    assert scenarios[-1].name == "curb 10 cm, 12 km/h, 80 kg" and scenarios[-1].kind == "curb"
    assert len({s.name for s in scenarios}) == len(scenarios)


def test_the_summary_spans_the_scenarios():
    result = evaluate(EvaluationRequest(designs=[{}], scenarios=[ROAD, ROAD | {"road_seed": 3, "name": "road 3"}]))
    f1 = result.values["f1"][:, 0]
    summary = result.to_dict()["summary"]["f1"]
    assert summary["mean"][0] == pytest.approx(f1.mean()) and summary["max"][0] == pytest.approx(f1.max())
    assert summary["std"][0] == pytest.approx(np.std(f1, ddof=1))


@pytest.mark.parametrize("body, loc", [
    ({"designs": [{"K_s": -1.0}], "scenarios": [ROAD]}, ("designs", 0, "K_s")),
    ({"designs": [{"nope": 1.0}], "scenarios": [ROAD]}, ("designs", 0, "nope")),
    ({"designs": [{}]}, ("scenarios",)),
    ({"designs": [{}], "scenarios": [ROAD], "matrix": {}}, ("scenarios",)),
    ({"designs": [{}], "scenarios": [ROAD], "flat_metrics": ["f9"]}, ("flat_metrics",)),
    ({"designs": [{}] * 50, "matrix": {}, "sensitivity": ["K_s"]}, ("designs",)),
    ({"matrix": {"speeds_kmh": [100]}}, ("matrix", "speeds_kmh")),
    ({"matrix": {"curb_heights": [-0.1]}}, ("matrix", "curb_heights")),
    ({"designs": [{"k_s": 0.3}], "scenarios": [ROAD]}, ("designs", 0, "k_s")),  # the paper model has no pitch
    ({"designs": [{"d_zf": 100.0}], "scenarios": [ROAD]}, ("designs", 0, "d_zf")),  # nor damped tyres in its kernel
    ({"designs": [{}], "scenarios": [ROAD], "sensitivity": ["user_x"]}, ("sensitivity",)),
    ({"designs": [{}], "scenarios": [ROAD], "model": "quarter"}, ("model",)),
])
def test_bad_requests_name_their_field(body, loc):
    with pytest.raises(ValidationError) as info:
        EvaluationRequest.model_validate(body)
    assert info.value.errors()[0]["loc"][:len(loc)] == loc
