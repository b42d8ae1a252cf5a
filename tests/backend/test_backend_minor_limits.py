"""Issue 22, item 6: cancelling a job with nothing left to stop is 409, request headers have a size limit, and a
password given as ?password= is hidden from the health details."""

import pytest

from backend.app.api.routes.health import _redact
from backend.app.core.config import Settings

API = "/api/v1"
STEP = {"scenario": {"kind": "step", "duration": 0.5}}


@pytest.mark.parametrize("path", ["simulations", "optimisations"])
def test_cancelling_a_cancelled_job_is_409(client, path):
    body = STEP if path == "simulations" else {"pop_size": 8, "n_gen": 2, "variables": {"K_s": [10000, 20000]}}
    job = client.post(f"{API}/{path}/", json=body).json()
    assert client.post(f"{API}/{path}/{job['id']}/cancel").status_code == 202
    again = client.post(f"{API}/{path}/{job['id']}/cancel")
    assert again.status_code == 409 and again.json()["detail"].endswith("already cancelled")


def test_request_headers_over_the_limit_are_431(client):
    limit = Settings.model_fields["MAX_HEADER_BYTES"].default
    assert client.get(f"{API}/health/", headers={"X-Padding": "x" * (limit - 1000)}).status_code == 200
    r = client.get(f"{API}/health/", headers={"X-Padding": "x" * 100_000})
    assert r.status_code == 431 and "MAX_HEADER_BYTES" in r.json()["detail"] and str(limit) in r.json()["detail"]
    assert client.get(f"{API}/health/?q={'x' * limit}").status_code == 431  # the query counts too


@pytest.mark.parametrize(("url", "hidden"), [
    ("postgresql+psycopg://app:s3cret@db:5432/wheelchair", "s3cret"),
    ("postgresql+psycopg://app@db/wheelchair?password=s3cret&sslmode=require", "s3cret"),
    ("postgresql+psycopg://db/wheelchair?sslmode=require&PASSWORD=s3cret", "s3cret"),
    ("redis://:r3dis@cache:6379/0", "r3dis"),
    ("rediss://cache:6379/0?password=r3dis", "r3dis"),
])
def test_redact_hides_every_password(url, hidden):
    redacted = _redact(url)
    assert hidden not in redacted and "***" in redacted
    assert redacted.split("://")[0] == url.split("://")[0]


def test_redact_keeps_the_rest():
    assert _redact("postgresql+psycopg://app@db/wheelchair?sslmode=require") == "postgresql+psycopg://app@db/wheelchair?sslmode=require"
