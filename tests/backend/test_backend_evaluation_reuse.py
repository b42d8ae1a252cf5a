"""POST /evaluations/ with reuse: the caller's identical evaluation answers instead of a new one (the design
sheet asks for its sensitivity on every visit); another request, or reuse not asked for, makes a new one."""

from fastapi.testclient import TestClient

from backend.app.main import create_app

API = "/api/v1/evaluations"
BODY = {"designs": [{"K_s": 12000, "N_s": 1500}], "scenarios": [{"kind": "step", "duration": 0.5}], "sensitivity": ["K_s"]}


def post(client, body):
    r = client.post(f"{API}/", json=body)
    assert r.status_code in (200, 202), r.text
    return r


def test_an_identical_evaluation_is_answered_by_the_one_there(db_url, make_settings):
    with TestClient(create_app(make_settings(db_url))) as client:
        first = post(client, BODY | {"label": "study x, design #3"})
        assert first.status_code == 202
        reordered = BODY | {"designs": [{"N_s": 1500, "K_s": 12000}], "reuse": True}
        same = post(client, reordered)
        assert same.status_code == 200 and same.json()["id"] == first.json()["id"]
        assert "reuse" not in same.json()["request"]
        assert post(client, BODY).status_code == 202  # reuse not asked for
        assert post(client, BODY | {"sensitivity": ["N_s"], "reuse": True}).status_code == 202  # another request
        assert client.get(f"{API}/").json()["count"] == 3
