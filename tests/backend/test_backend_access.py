"""Access control: every route of the OpenAPI schema x (no key, wrong key, other key, right key).

The route list is read from the app's own schema, so a new route is tested without being named
here; a route hidden from the schema fails test_every_api_route_is_in_the_schema.
"""

import pytest
from fastapi.routing import APIRoute
from fastapi.testclient import TestClient

from backend.app.core.config import Settings
from backend.app.core.security import ApiKeyError, owner_of, parse_api_keys
from backend.app.main import create_app

API = "/api/v1"
KEYS = {"alice": "alice-secret-key-1", "bob": "bob-secret-key-2"}
PUBLIC = {("GET", f"{API}/health/")}
BODIES = {
    f"{API}/optimisations/": {"pop_size": 8, "n_gen": 2, "variables": {"K_s": [10000, 20000]}},
    f"{API}/simulations/": {"scenario": {"kind": "step", "duration": 0.5}},
}
WHO = {"none": None, "wrong": "alice-secret-key-", "other": KEYS["bob"], "owner": KEYS["alice"]}


def _settings(tmp_path, **extra) -> Settings:
    values = dict(
        DATABASE_URL=f"sqlite:///{tmp_path / 'access.db'}",
        REDIS_URL=None,
        CELERY_BROKER_URL=None,
        EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp_path / 'broker.db'}",
        FRONTEND_DIR=tmp_path / "frontend",
        API_KEYS=",".join(f"{name}:{key}" for name, key in KEYS.items()),
        MAX_ACTIVE_STUDIES_PER_KEY=10_000,
        MAX_ACTIVE_SIMULATIONS_PER_KEY=10_000,
    )
    return Settings(_env_file=None, **(values | extra))


def _routes() -> list[tuple[str, str]]:
    schema = create_app(Settings(_env_file=None, FRONTEND_DIR="/nonexistent")).openapi()
    return [(method.upper(), path) for path, operations in schema["paths"].items() for method in operations]


ROUTES = _routes()


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("access")
    (tmp / "frontend").mkdir()
    (tmp / "frontend" / "index.html").write_text("<h1>dashboard</h1>")
    with TestClient(create_app(_settings(tmp))) as test_client:
        yield test_client


def _auth(key: str | None) -> dict[str, str]:
    return {} if key is None else {"Authorization": f"Bearer {key}"}


@pytest.fixture
def alice(client):
    """A cancelled optimisation and a cancelled simulation (so their event streams end), both Alice's."""
    headers = _auth(KEYS["alice"])
    job = client.post(f"{API}/optimisations/", json=BODIES[f"{API}/optimisations/"], headers=headers).json()
    client.post(f"{API}/optimisations/{job['id']}/cancel", headers=headers)
    sim = client.post(f"{API}/simulations/", json=BODIES[f"{API}/simulations/"], headers=headers).json()
    client.post(f"{API}/simulations/{sim['id']}/cancel", headers=headers)
    return {"job_id": job["id"], "sim_id": sim["id"]}


def test_route_list_is_complete():
    assert len(ROUTES) >= 17
    assert ("GET", f"{API}/optimisations/{{job_id}}/events") in ROUTES


def test_every_api_route_is_in_the_schema():
    app = create_app(Settings(_env_file=None, FRONTEND_DIR="/nonexistent"))
    hidden = [
        (method, route.path) for route in app.routes if isinstance(route, APIRoute) and route.path.startswith(API)
        for method in route.methods if (method, route.path) not in ROUTES
    ]
    assert hidden == [(m, f"{API}/openapi.json") for m in ("GET",)], "a route is hidden from the access test"


@pytest.mark.parametrize("who", list(WHO))
@pytest.mark.parametrize(("method", "path"), ROUTES, ids=[f"{m} {p}" for m, p in ROUTES])
def test_access(client, alice, method, path, who):
    url = path.format(**alice)
    r = client.request(method, url, headers=_auth(WHO[who]), json=BODIES.get(path) if method == "POST" else None)
    if (method, path) in PUBLIC:
        assert r.status_code == 200, r.text
    elif who in {"none", "wrong"}:
        assert r.status_code == 401, r.text
        assert "API key" in r.json()["detail"] and r.headers["www-authenticate"] == "Bearer"
    elif who == "other" and "{" in path:
        assert r.status_code == 404, r.text
        assert url.split("/")[4] in r.json()["detail"]  # names the id it did not find
    else:
        assert 200 <= r.status_code < 300 or (r.status_code == 409 and path.endswith("/histories")), r.text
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
