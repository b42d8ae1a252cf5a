"""The work budget of one request, checked at submission (issue 22, item 2): a 422 at the field, naming MAX_ROAD_TERMS.

A study with a class H road of 2000 sines over 60 s at 60 km/h tried to allocate 29.8 GiB and the same
simulation ran for minutes; both are refused now, with the default settings, while the presets pass.
"""

import pytest

from backend.app.api.convert import road_terms
from backend.app.core.config import Settings
from wheelchair.presets import PRESETS
from wheelchair.scenarios import Scenario

API = "/api/v1"
HUGE_ROAD = {"kind": "random", "road_class": "H", "n_sines": 2000, "duration": 60, "speed_kmh": 60}


@pytest.mark.parametrize(("path", "body", "loc"), [
    ("simulations", {"scenario": HUGE_ROAD}, ["body", "scenario", "n_sines"]),
    ("optimisations", {"scenarios": [{"kind": "step"}, HUGE_ROAD], "pop_size": 8, "n_gen": 2},
     ["body", "scenarios", 1, "n_sines"]),
])
def test_a_request_over_the_road_budget_is_422_at_its_field(client, path, body, loc):
    response = client.post(f"{API}/{path}/", json=body)
    assert response.status_code == 422, response.text
    (error,) = response.json()["detail"]
    assert error["loc"] == loc
    assert f"MAX_ROAD_TERMS={Settings.model_fields['MAX_ROAD_TERMS'].default}" in error["msg"]


def test_the_presets_and_the_largest_accepted_road_pass(client):
    limit = Settings.model_fields["MAX_ROAD_TERMS"].default
    assert all(road_terms(s) <= limit for spec in PRESETS.values() for s in spec.scenarios)
    largest = {"kind": "random", "n_sines": 2000, "duration": 11.25}  # 25 m at 8 km/h: 2000 x 50 000 points
    assert road_terms(Scenario(**largest)) <= limit
    assert client.post(f"{API}/simulations/", json={"scenario": largest}).status_code == 202
    over = largest | {"duration": 11.3}
    assert client.post(f"{API}/simulations/", json={"scenario": over}).status_code == 422
