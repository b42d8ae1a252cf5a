"""Access control: every route of the app x (no key, wrong key, other key, right key).

Each route has its rule written out in ACCESS; the routes are read from the app itself, so a new
route without a rule fails test_every_route_has_an_access_rule.
"""

import pytest
from fastapi import FastAPI, routing
from fastapi.testclient import TestClient

from backend.app.core.config import Settings
from backend.app.core.security import ApiKeyError, owner_of, parse_api_keys
from backend.app.main import create_app

API = "/api/v1"
KEYS = {"alice": "alice-secret-key-1", "bob": "bob-secret-key-2"}
PUBLIC, KEY, OWNER = "public", "any key", "owner's key"  # OWNER: another key gets 404, as if there were no such job
OPERATOR = "operator key"  # OPERATOR_KEY only: an API key gets 403
OPERATOR_KEY = "operator-secret-key-3"
ACCESS = {
    ("GET", f"{API}/health/"): PUBLIC,
    ("GET", f"{API}/health/details"): OPERATOR,
    ("GET", f"{API}/openapi.json"): PUBLIC,  # unless DOCS_PUBLIC=false: test_docs_can_be_closed
    ("GET", "/docs"): PUBLIC,
    ("GET", "/vendor/plotly.min.js"): PUBLIC,
    ("GET", f"{API}/defaults/"): KEY,
    ("GET", f"{API}/defaults/parameters"): KEY,
    ("GET", f"{API}/defaults/design-variables"): KEY,
    ("GET", f"{API}/defaults/objectives"): KEY,
    ("GET", f"{API}/defaults/scenarios"): KEY,
    ("GET", f"{API}/defaults/presets"): KEY,
    ("GET", f"{API}/defaults/models"): KEY,
    ("POST", f"{API}/simulations/"): KEY,
    ("GET", f"{API}/simulations/"): KEY,
    ("GET", f"{API}/simulations/{{sim_id}}"): OWNER,
    ("DELETE", f"{API}/simulations/{{sim_id}}"): OWNER,
    ("GET", f"{API}/simulations/{{sim_id}}/histories"): OWNER,
    ("GET", f"{API}/simulations/{{sim_id}}/histories.csv"): OWNER,
    ("GET", f"{API}/simulations/{{sim_id}}/events"): OWNER,
    ("POST", f"{API}/simulations/{{sim_id}}/cancel"): OWNER,
    ("POST", f"{API}/evaluations/"): KEY,
    ("GET", f"{API}/evaluations/"): KEY,
    ("GET", f"{API}/evaluations/{{evaluation_id}}"): OWNER,
    ("DELETE", f"{API}/evaluations/{{evaluation_id}}"): OWNER,
    ("GET", f"{API}/evaluations/{{evaluation_id}}/events"): OWNER,
    ("POST", f"{API}/evaluations/{{evaluation_id}}/cancel"): OWNER,
    ("POST", f"{API}/optimisations/"): KEY,
    ("GET", f"{API}/optimisations/"): KEY,
    ("GET", f"{API}/optimisations/{{job_id}}"): OWNER,
    ("GET", f"{API}/optimisations/compare"): OWNER,  # of the caller's studies: another key's are 404
    ("DELETE", f"{API}/optimisations/{{job_id}}"): OWNER,
    ("PATCH", f"{API}/optimisations/{{job_id}}"): OWNER,
    ("GET", f"{API}/optimisations/{{job_id}}/progress"): OWNER,
    ("GET", f"{API}/optimisations/{{job_id}}/events"): OWNER,
    ("GET", f"{API}/optimisations/{{job_id}}/front"): OWNER,
    ("GET", f"{API}/optimisations/{{job_id}}/front.json"): OWNER,
    ("GET", f"{API}/optimisations/{{job_id}}/front.csv"): OWNER,
    ("POST", f"{API}/optimisations/{{job_id}}/cancel"): OWNER,
}
BODIES = {
    f"{API}/optimisations/": {"pop_size": 8, "n_gen": 2, "variables": {"K_s": [10000, 20000]}},
    f"{API}/simulations/": {"scenario": {"kind": "step", "duration": 0.5}},
    f"{API}/evaluations/": {"designs": [{}], "scenarios": [{"kind": "step", "duration": 0.5}]},
    f"{API}/optimisations/{{job_id}}": {"name": "renamed", "notes": "a note"},  # PATCH
}
QUERIES = {f"{API}/optimisations/compare": "?ids={job_id},{job_id2}"}  # two of Alice's studies
WHO = {"none": None, "wrong": "alice-secret-key-", "other": KEYS["bob"], "owner": KEYS["alice"]}


def _settings(tmp_path, **extra) -> Settings:
    values = dict(
        DATABASE_URL=f"sqlite:///{tmp_path / 'access.db'}",
        REDIS_URL=None,
        CELERY_BROKER_URL=None,
        EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp_path / 'broker.db'}",
        FRONTEND_DIR=tmp_path / "frontend",
        API_KEYS=",".join(f"{name}:{key}" for name, key in KEYS.items()),
        OPERATOR_KEY=OPERATOR_KEY,
        MAX_ACTIVE_STUDIES_PER_KEY=10_000,
        MAX_ACTIVE_SIMULATIONS_PER_KEY=10_000,
        MAX_ACTIVE_EVALUATIONS_PER_KEY=10_000,
    )
    return Settings(_env_file=None, **(values | extra))


def _app(tmp) -> FastAPI:
    (tmp / "frontend").mkdir(exist_ok=True)
    (tmp / "frontend" / "index.html").write_text("<h1>dashboard</h1>")
    return create_app(_settings(tmp))


def _routes(app) -> set[tuple[str, str]]:
    """(method, path) of every route the app answers, the included routers' ones too (the static mount aside)."""
    found = routing.iter_route_contexts(app.routes) if hasattr(routing, "iter_route_contexts") else app.routes
    return {(method, route.path) for route in found for method in (getattr(route, "methods", None) or ())}


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(_app(tmp_path_factory.mktemp("access"))) as test_client:
        yield test_client


def _auth(key: str | None) -> dict[str, str]:
    return {} if key is None else {"Authorization": f"Bearer {key}"}


@pytest.fixture
def alice(client):
    """Two cancelled optimisations and a cancelled simulation (so their event streams end), all Alice's."""
    headers = _auth(KEYS["alice"])
    job, job2 = (client.post(f"{API}/optimisations/", json=BODIES[f"{API}/optimisations/"], headers=headers).json()
                 for _ in range(2))
    for cancelled in (job, job2):
        client.post(f"{API}/optimisations/{cancelled['id']}/cancel", headers=headers)
    sim = client.post(f"{API}/simulations/", json=BODIES[f"{API}/simulations/"], headers=headers).json()
    client.post(f"{API}/simulations/{sim['id']}/cancel", headers=headers)
    evaluation = client.post(f"{API}/evaluations/", json=BODIES[f"{API}/evaluations/"], headers=headers).json()
    client.post(f"{API}/evaluations/{evaluation['id']}/cancel", headers=headers)
    return {"job_id": job["id"], "job_id2": job2["id"], "sim_id": sim["id"], "evaluation_id": evaluation["id"]}


def test_every_route_has_an_access_rule(tmp_path):
    routes = _routes(_app(tmp_path))
    assert routes - set(ACCESS) == set(), "a route without an access rule: add it to ACCESS"
    assert set(ACCESS) - routes == set(), "ACCESS names a route the app does not have"


@pytest.mark.parametrize("who", list(WHO))
@pytest.mark.parametrize(("method", "path"), list(ACCESS), ids=[f"{m} {p}" for m, p in ACCESS])
def test_access(client, alice, method, path, who):
    url, rule = (path + QUERIES.get(path, "")).format(**alice), ACCESS[(method, path)]
    r = client.request(method, url, headers=_auth(WHO[who]), json=BODIES.get(path) if method in {"POST", "PATCH"} else None)
    if rule == PUBLIC:
        assert r.status_code == 200, r.text
    elif rule == OPERATOR:
        assert r.status_code == (401 if who in {"none", "wrong"} else 403), r.text
        assert "OPERATOR_KEY" in r.json()["detail"]
    elif who in {"none", "wrong"}:
        assert r.status_code == 401, r.text
        assert "API key" in r.json()["detail"] and r.headers["www-authenticate"] == "Bearer"
    elif who == "other" and rule == OWNER:
        assert r.status_code == 404, r.text
        named = alice["job_id"] if path.endswith("/compare") else url.split("/")[4]
        assert named in r.json()["detail"]  # names the id it did not find
    else:  # a cancelled study has no front to compare, nor a cancelled simulation histories, nor anything to cancel:
        # 409, not 401 or 404
        assert 200 <= r.status_code < 300 or (
            r.status_code == 409 and path.endswith(("/histories", "/histories.csv", "/compare", "/cancel"))), r.text
    if method == "GET" and path in {f"{API}/optimisations/", f"{API}/simulations/"} and r.status_code == 200:
        listed = {item["id"] for item in r.json()["data"]}
        assert (alice["job_id"] in listed or alice["sim_id"] in listed) == (who == "owner")


@pytest.mark.parametrize("header", ["Basic YWxpY2U6eA==", "Bearer", f"bearer {KEYS['alice']}x", KEYS["alice"]])
def test_malformed_authorization_is_401(client, header):
    r = client.get(f"{API}/optimisations/", headers={"Authorization": header})
    assert r.status_code == 401 and "Authorization: Bearer" in r.json()["detail"]


def test_docs_schema_and_dashboard_are_public(client):
    assert client.get("/docs").status_code == 200
    assert client.get(f"{API}/openapi.json").json()["components"]["securitySchemes"]["HTTPBearer"]["scheme"] == "bearer"
    assert "dashboard" in client.get("/").text
    health = client.get(f"{API}/health/").json()
    assert health["auth"] == "api_key"
    assert set(health) == {"status", "auth", "down", "api", "database", "broker"} and "url" not in health["database"]


def test_health_details_need_the_operator_key(client, tmp_path):
    """Issue 22: any API key saw the deployment's URLs; now only OPERATOR_KEY does (none set: no API key does)."""
    assert client.get(f"{API}/health/details").status_code == 401
    assert client.get(f"{API}/health/details", headers=_auth(KEYS["bob"])).status_code == 403
    details = client.get(f"{API}/health/details", headers=_auth(OPERATOR_KEY)).json()
    assert details["database"]["url"].startswith("sqlite:///") and "revision" in details["database"]
    assert client.get(f"{API}/optimisations/", headers=_auth(OPERATOR_KEY)).status_code == 401  # not an API key
    with TestClient(create_app(_settings(tmp_path, OPERATOR_KEY=""))) as without:
        assert without.get(f"{API}/health/details", headers=_auth(KEYS["alice"])).status_code == 403


def test_docs_can_be_closed(tmp_path):
    with TestClient(create_app(_settings(tmp_path, DOCS_PUBLIC=False))) as client:
        assert client.get("/docs").status_code == 401
        assert client.get(f"{API}/openapi.json").status_code == 401
        assert client.get(f"{API}/openapi.json", headers=_auth(KEYS["bob"])).status_code == 200


def test_open_mode_says_so(tmp_path):
    with TestClient(create_app(_settings(tmp_path, API_KEYS=""))) as client:
        assert client.get(f"{API}/health/").json()["auth"] == "open"
        assert client.get(f"{API}/optimisations/").status_code == 200


def test_cors_closed_by_default_and_open_for_listed_origins(client, tmp_path):
    preflight = {"Origin": "https://evil.example", "Access-Control-Request-Method": "POST"}
    r = client.options(f"{API}/optimisations/", headers=preflight)
    assert "access-control-allow-origin" not in r.headers
    with TestClient(create_app(_settings(tmp_path, CORS_ORIGINS="https://chairs.example"))) as cors:
        ok = cors.options(f"{API}/optimisations/", headers=preflight | {"Origin": "https://chairs.example"})
        assert ok.status_code == 200 and ok.headers["access-control-allow-origin"] == "https://chairs.example"
        assert "authorization" in ok.headers["access-control-allow-headers"].lower()
        assert "access-control-allow-origin" not in cors.options(f"{API}/optimisations/", headers=preflight).headers


def test_api_keys_parsing():
    keys = parse_api_keys(" alice:k1 , plainkey ,bob:k2")
    assert keys["alice"] == "k1" and keys["bob"] == "k2"
    (plain,) = set(keys) - {"alice", "bob"}
    assert plain.startswith("key-") and keys[plain] == "plainkey" and "plainkey" not in plain
    assert owner_of(keys, "k2") == "bob" and owner_of(keys, "k") is None and owner_of(keys, "") is None
    for bad in ("alice:k1,alice:k2", "a:k1,b:k1", "alice:", ":k"):
        with pytest.raises(ApiKeyError):
            parse_api_keys(bad)
    with pytest.raises(ApiKeyError):
        create_app(Settings(_env_file=None, API_KEYS="a:x,a:y", FRONTEND_DIR="/nonexistent"))
    assert "k1" not in repr(Settings(_env_file=None, API_KEYS="alice:k1"))
