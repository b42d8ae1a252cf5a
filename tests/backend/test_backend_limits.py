"""Limits from the settings: each refusal names its setting; NaN and infinities refused in every float field."""

import json

import pytest
from fastapi.testclient import TestClient

from backend.app.main import create_app
from backend.app.schemas import OptimisationCreate, SimulationCreate
from wheelchair.scenarios import KINDS, Scenario

API = "/api/v1"
SMALL = {"pop_size": 12, "n_gen": 4, "variables": {"K_s": [10000, 20000]}}
STEP = {"scenario": {"kind": "step", "duration": 0.5}}
LIMITS = dict(
    MAX_POP_SIZE=100,
    MAX_GENERATIONS=50,
    MAX_EVALUATIONS=2000,
    MAX_RUN_DURATION=10.0,
    MAX_SINES=300,
    MAX_SCENARIOS=3,
    MAX_SIMULATED_SECONDS=40_000,
    MAX_BODY_BYTES=4096,
    MAX_ACTIVE_STUDIES_PER_KEY=2,
    MAX_ACTIVE_SIMULATIONS_PER_KEY=3,
)


@pytest.fixture
def client(make_settings, tmp_path):
    settings = make_settings(f"sqlite:///{tmp_path / 'limits.db'}", API_KEYS="alice:ka,bob:kb", **LIMITS)
    with TestClient(create_app(settings), headers={"Authorization": "Bearer ka"}) as test_client:
        yield test_client


def _refused(response, loc: tuple, setting: str) -> None:
    assert response.status_code == 422, response.text
    (error,) = response.json()["detail"]
    assert tuple(error["loc"]) == ("body", *loc) and f"{setting}={LIMITS[setting]}" in error["msg"]


@pytest.mark.parametrize(
    ("path", "body", "loc", "setting"),
    [
        ("optimisations", SMALL | {"pop_size": 101}, ("pop_size",), "MAX_POP_SIZE"),
        ("optimisations", SMALL | {"n_gen": 51}, ("n_gen",), "MAX_GENERATIONS"),
        ("optimisations", SMALL | {"pop_size": 50, "n_gen": 41}, ("n_gen",), "MAX_EVALUATIONS"),
        ("optimisations", SMALL | {"scenarios": [{"duration": 10.5}]}, ("scenarios", 0, "duration"), "MAX_RUN_DURATION"),
        ("optimisations", SMALL | {"scenarios": [{"n_sines": 301, "duration": 5}]}, ("scenarios", 0, "n_sines"),
         "MAX_SINES"),
        ("optimisations", SMALL | {"scenarios": [{"duration": 5}, {"kind": "curb", "duration": 10.5}]},
         ("scenarios", 1, "duration"), "MAX_RUN_DURATION"),
        ("optimisations", SMALL | {"scenarios": [{"kind": "step", "duration": 1}] * 4}, ("scenarios",), "MAX_SCENARIOS"),
        # 50 x 40 evaluations x 3 scenarios x 10 s = 60 000 simulated seconds, over 40 000
        ("optimisations", SMALL | {"pop_size": 50, "n_gen": 40, "scenarios": [{"kind": "curb", "duration": 10}] * 3},
         ("scenarios",), "MAX_SIMULATED_SECONDS"),
        ("simulations", {"scenario": {"kind": "random", "duration": 11}}, ("scenario", "duration"), "MAX_RUN_DURATION"),
        ("simulations", {"scenario": {"kind": "random", "n_sines": 400, "duration": 1.0}}, ("scenario", "n_sines"),
         "MAX_SINES"),  # a duration: one period of 400 sines (34 s) would exceed MAX_RUN_DURATION first
    ],
)
def test_request_limits_are_422_naming_the_setting(client, path, body, loc, setting):
    _refused(client.post(f"{API}/{path}/", json=body), loc, setting)


def test_limits_allow_what_they_allow(client):
    assert client.post(f"{API}/optimisations/", json=SMALL | {"pop_size": 50, "n_gen": 40}).status_code == 202
    assert client.post(f"{API}/simulations/", json={"scenario": {"kind": "random", "duration": 10}}).status_code == 202


def test_default_duration_counts(make_settings, tmp_path):
    """A scenario's own default duration (random road: 5 s) is checked too."""
    settings = make_settings(f"sqlite:///{tmp_path / 'd.db'}", MAX_RUN_DURATION=4.0)
    with TestClient(create_app(settings)) as client:
        r = client.post(f"{API}/simulations/", json={"scenario": {"kind": "random"}})
    assert r.status_code == 422 and "MAX_RUN_DURATION=4.0" in r.json()["detail"][0]["msg"]


def test_body_over_the_limit_is_413(client):
    big = json.dumps(SMALL | {"name": "x" * 5000})
    r = client.post(f"{API}/optimisations/", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413 and "MAX_BODY_BYTES" in r.json()["detail"] and "4096" in r.json()["detail"]

    def chunks():  # no Content-Length: counted as it arrives
        for _ in range(10):
            yield b" " * 1000
    r = client.post(f"{API}/optimisations/", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413 and "limit of 4096 bytes (MAX_BODY_BYTES)" in r.json()["detail"]
    assert client.get(f"{API}/optimisations/").json()["count"] == 0


def test_active_studies_per_key_is_429(client):
    for _ in range(2):
        assert client.post(f"{API}/optimisations/", json=SMALL).status_code == 202
    r = client.post(f"{API}/optimisations/", json=SMALL)
    assert r.status_code == 429 and "MAX_ACTIVE_STUDIES_PER_KEY=2" in r.json()["detail"]
    assert r.headers["retry-after"]
    other = client.post(f"{API}/optimisations/", json=SMALL, headers={"Authorization": "Bearer kb"})
    assert other.status_code == 202, "the limit is per key"
    first = client.get(f"{API}/optimisations/").json()["data"][0]
    client.post(f"{API}/optimisations/{first['id']}/cancel")  # a finished job no longer counts
    assert client.post(f"{API}/optimisations/", json=SMALL).status_code == 202


def test_active_simulations_per_key_is_429(client):
    for _ in range(3):
        assert client.post(f"{API}/simulations/", json=STEP).status_code == 202
    r = client.post(f"{API}/simulations/", json=STEP)
    assert r.status_code == 429 and "MAX_ACTIVE_SIMULATIONS_PER_KEY=3" in r.json()["detail"]


def _float_fields(model, prefix=()) -> list[tuple[str, ...]]:
    """Paths of every float field of a request model, nested models included (a scenario: every kind's)."""
    paths = []
    for name, field in model.model_fields.items():
        annotation = str(field.annotation)
        if field.annotation is Scenario:
            paths += [(*prefix, name, kind_field) for kind_field in KIND_OF_FLOAT]
        elif isinstance(field.annotation, type) and hasattr(field.annotation, "model_fields"):
            paths += _float_fields(field.annotation, (*prefix, name))
        elif "float" in annotation:
            paths.append((*prefix, name))
    return paths


def _with(body: dict, path: tuple[str, ...], literal: str) -> str:
    """The JSON of body with `path` set to a bare literal (NaN, Infinity, 1e999 are not JSON values); a
    scenario's field in a scenario of the first kind that has it."""
    marker = "__VALUE__"
    tree = json.loads(json.dumps(body))
    node = tree
    for key in path[:-1]:
        node = node.setdefault(key, {})
    if path[0] == "scenario":
        node["kind"] = KIND_OF_FLOAT[path[-1]]
    node[path[-1]] = marker
    return json.dumps(tree).replace(f'"{marker}"', literal)


KIND_OF_FLOAT = {path[0]: kind for kind, cls in reversed(KINDS.items()) for path in _float_fields(cls)}
FLOAT_CASES = [("optimisations", p) for p in _float_fields(OptimisationCreate)] + [
    ("simulations", p) for p in _float_fields(SimulationCreate)
]


def test_float_field_list_is_complete():
    found = {p for _, p in FLOAT_CASES}
    assert {("variables",), ("ftol",), ("crossover_eta",), ("scenario", "speed_kmh"), ("overrides",)} <= found
    assert len(FLOAT_CASES) >= 19


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999"])
@pytest.mark.parametrize(("path", "field"), FLOAT_CASES, ids=[f"{p}:{'.'.join(f)}" for p, f in FLOAT_CASES])
def test_non_finite_numbers_are_rejected_everywhere(client, path, field, literal):
    base = SMALL if path == "optimisations" else STEP
    if field == ("variables",):
        field, value = ("variables", "K_s"), f"[10000, {literal}]"
    elif field == ("overrides",):
        field, value = ("overrides", "K_s"), literal
    else:
        value = literal
    r = client.post(f"{API}/{path}/", content=_with(base, field, value), headers={"content-type": "application/json"})
    assert r.status_code == 422, r.text
    assert any(tuple(e["loc"][1 : 1 + len(field)]) == field for e in r.json()["detail"]), r.text
