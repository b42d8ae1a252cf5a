"""422 for bad input, with the offending field named in `loc`."""

import pytest

API = "/api/v1"
SMALL = {"pop_size": 12, "n_gen": 4, "variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]}}


def _errors(response):
    assert response.status_code == 422, response.text
    return response.json()["detail"]


def _locs(response):
    return [tuple(e["loc"]) for e in _errors(response)]


def test_unknown_field_is_rejected(client):
    r = client.post(f"{API}/optimisations/", json=SMALL | {"popsize": 10})
    assert ("body", "popsize") in _locs(r)
    assert _errors(r)[0]["type"] == "extra_forbidden"


def test_unknown_field_in_nested_scenario(client):
    r = client.post(f"{API}/optimisations/", json=SMALL | {"scenarios": [{"kind": "random", "roadclass": "B"}]})
    assert ("body", "scenarios", 0, "roadclass") in _locs(r)


@pytest.mark.parametrize("bounds", [[20000, 10000], [15000, 15000]])
def test_lower_bound_must_be_below_upper(client, bounds):
    r = client.post(f"{API}/optimisations/", json=SMALL | {"variables": {"K_s": bounds}})
    errors = _errors(r)
    assert tuple(errors[0]["loc"]) == ("body", "variables", "K_s")
    assert "lower bound" in errors[0]["msg"]


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_non_finite_numbers_are_rejected(client, literal):
    body = '{"pop_size": 12, "n_gen": 4, "variables": {"K_s": [10000, %s]}}' % literal
    r = client.post(f"{API}/optimisations/", content=body, headers={"content-type": "application/json"})
    assert any(loc[:3] == ("body", "variables", "K_s") for loc in _locs(r))


def test_nan_in_scenario_is_rejected(client):
    body = '{"scenario": {"kind": "random", "speed_kmh": NaN}}'
    r = client.post(f"{API}/simulations/", content=body, headers={"content-type": "application/json"})
    assert ("body", "scenario", "speed_kmh") in _locs(r)


def test_unknown_variable_name(client):
    r = client.post(f"{API}/optimisations/", json=SMALL | {"variables": {"K_spring": [1, 2]}})
    assert ("body", "variables", "K_spring", "[key]") in _locs(r)


def test_unknown_objective(client):
    r = client.post(f"{API}/optimisations/", json=SMALL | {"objectives": ["f1", "f9"]})
    assert ("body", "objectives", 1) in _locs(r)


def test_bad_road_class(client):
    r = client.post(f"{API}/optimisations/", json=SMALL | {"scenarios": [{"kind": "random", "road_class": "Z"}]})
    assert ("body", "scenarios", 0, "road_class") in _locs(r)
    r = client.post(f"{API}/simulations/", json={"scenario": {"road_class": "b"}})
    assert ("body", "scenario", "road_class") in _locs(r)


def test_road_class_and_phi0_together_rejected_by_the_science(client):
    r = client.post(f"{API}/simulations/", json={"scenario": {"road_class": "B", "phi0": 1e-5}})
    errors = _errors(r)
    assert tuple(errors[0]["loc"]) == ("body", "scenario", "phi0")
    assert "not both" in errors[0]["msg"]


def test_unknown_parameter_override(client):
    r = client.post(f"{API}/simulations/", json={"overrides": {"spring": 1.0}})
    assert ("body", "overrides", "spring", "[key]") in _locs(r)


def test_invalid_parameter_value_rejected_by_the_science(client):
    r = client.post(f"{API}/simulations/", json={"overrides": {"K_s": -5.0}})
    errors = _errors(r)
    assert tuple(errors[0]["loc"]) == ("body", "overrides", "K_s")


@pytest.mark.parametrize(
    ("overrides", "loc", "reason"),
    [
        ({"r0_f": 1.8}, ("body", "overrides", "r0_f"), "r0_f = 1.8: no static equilibrium: the unladen chair has no rest"),
        ({"K_s": 5.96e7, "e": 0.0016}, ("body", "overrides"), "K_s = 5.96e+07, e = 0.0016: no static equilibrium found"),
        # the paper model's chassis cannot pitch: a spring 5x the paper's lifts the empty chair's caster at rest
        ({"K_s": 5e4}, ("body", "overrides", "K_s"),
         "K_s = 50000: no static equilibrium on both tyres: at rest the front tyre does not touch the road"),
    ],
)
def test_a_chair_without_static_equilibrium_is_refused_at_submission(client, overrides, loc, reason):
    """Judged by the science (the run's own equilibria, a few ms) instead of failing in the worker naming m_s."""
    r = client.post(f"{API}/simulations/", json={"overrides": overrides})  # the default scenario: the paper's road
    (error,) = _errors(r)
    assert tuple(error["loc"]) == loc and error["msg"].startswith(reason), error
    assert client.post(f"{API}/simulations/", json={"overrides": {"e": 0.0016}}).status_code == 202  # alone it stands


def test_a_study_whose_fixed_geometry_meets_no_design_condition_is_refused_at_submission(client):
    """f = -5 m asks for a spring of 6.18 m by the design condition: no chair, a 422 at the parameter."""
    (error,) = _errors(client.post(f"{API}/optimisations/", json=SMALL | {"parameters": {"f": -5.0}}))
    assert tuple(error["loc"]) == ("body", "parameters", "f") and "natural length 6.18 m" in error["msg"], error


@pytest.mark.parametrize(
    "field, value",
    [("pop_size", 2), ("pop_size", 10**6), ("n_gen", 0), ("crossover_prob", 1.5), ("ftol", 0), ("seed", -1)],
)
def test_out_of_range_settings(client, field, value):
    r = client.post(f"{API}/optimisations/", json=SMALL | {field: value})
    assert ("body", field) in _locs(r)


def test_wrong_types(client):
    r = client.post(f"{API}/simulations/", json={"user_mass": "maybe", "scenario": {"duration": "long"}})
    assert {("body", "user_mass"), ("body", "scenario", "duration")} <= set(_locs(r))


def test_bad_query_parameters(client):
    assert client.get(f"{API}/optimisations/", params={"status": "sleeping"}).status_code == 422
    assert client.get(f"{API}/optimisations/", params={"limit": 0}).status_code == 422


def test_nothing_was_queued_by_rejected_requests(client):
    client.post(f"{API}/optimisations/", json=SMALL | {"popsize": 10})
    assert client.get(f"{API}/optimisations/").json()["count"] == 0
