"""Hostile input (issue 13): strings UTF-8 or PostgreSQL cannot carry, impossible ids, on both databases."""

import re

import pytest
from fastapi.testclient import TestClient

from backend.app.main import create_app

API = "/api/v1"
SURROGATE_BODIES = [
    ("optimisations", '{"objectives": ["\\udfff", "f2"]}'),
    ("optimisations", '{"name": "\\udfff"}'),
    ("optimisations", '{"scenarios": [{"kind": "\\ud800x"}]}'),
    ("optimisations", '{"variables": {"\\udfff": [1, 2]}}'),
    ("simulations", '{"overrides": {"\\udfff": 1}}'),
    ("simulations", '{"start": "\\udc80"}'),
]


@pytest.fixture
def client(make_settings, db_url):
    with TestClient(create_app(make_settings(db_url))) as test_client:
        yield test_client


@pytest.mark.parametrize("resource, body", SURROGATE_BODIES)
def test_lone_surrogate_is_a_422_not_a_500(client, resource, body):
    r = client.post(f"{API}/{resource}/", content=body, headers={"content-type": "application/json"})
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"][0] == "body"
    assert client.get(f"{API}/{resource}/").json()["count"] == 0


def _id_routes(client) -> list[tuple[str, str]]:
    """(method, path) of every route with an id in its path, from the app's own schema."""
    paths = client.get(f"{API}/openapi.json").json()["paths"]
    return [(method, path) for path, operations in paths.items() if "{" in path for method in operations]


@pytest.mark.parametrize("bad_id", ["%00", "a%00b", "0" * 31 + "%00", "%1b", "x" * 2000])
def test_an_impossible_id_is_a_404_on_every_id_route(make_settings, db_url, bad_id):
    with TestClient(create_app(make_settings(db_url)), raise_server_exceptions=False) as client:
        routes = _id_routes(client)
        assert len(routes) >= 13, routes  # both kinds: read, delete, cancel, events, and their own routes
        for method, path in routes:
            url = re.sub(r"\{[a-z_]+\}", bad_id, path)
            r = client.request(method, url)
            assert r.status_code in (404, 422), f"{method} {url}: {r.status_code} {r.text[:300]}"
            assert r.json()["detail"]


@pytest.mark.parametrize("name", ["a\x00b", "\x00", "tab\there", "line\nbreak", "\x1b[31mred", "\x7f", "\x85"])
def test_control_characters_in_a_name_are_a_422_at_the_field(client, name):
    r = client.post(f"{API}/optimisations/", json={"name": name, "pop_size": 12, "n_gen": 2})
    assert r.status_code == 422, r.text
    (error,) = r.json()["detail"]
    assert error["loc"] == ["body", "name"] and "control characters" in error["msg"], error
    assert client.get(f"{API}/optimisations/").json()["count"] == 0
    ok = client.post(f"{API}/optimisations/", json={"name": "Ø 250 × 400, séance 2", "pop_size": 12, "n_gen": 2})
    assert ok.status_code == 202 and ok.json()["name"] == "Ø 250 × 400, séance 2"
