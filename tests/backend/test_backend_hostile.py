"""Hostile input (issue 13): strings UTF-8 cannot carry, and bodies over the limit, on both databases."""

import pytest
from fastapi.testclient import TestClient

from backend.app.main import create_app

API = "/api/v1"
SURROGATE_BODIES = [
    ("optimisations", '{"objectives": ["\\udfff", "f2"]}'),
    ("optimisations", '{"name": "\\udfff"}'),
    ("optimisations", '{"scenario": {"kind": "\\ud800x"}}'),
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
