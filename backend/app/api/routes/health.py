"""Health: API, database (and its migration revision) and broker reachability.

The public check says only ok or not per component; the URLs (user, host, database name) and
error texts describe the deployment, so they need the operator's key (OPERATOR_KEY, /health/details).
"""

import re
from typing import Any

from celery import Celery
from fastapi import APIRouter, Depends, Request, Response
from sqlalchemy import text

from backend.app.api.deps import CeleryDep, SettingsDep, require_operator
from backend.app.core.config import Settings
from backend.app.core.migrate import current_revision, head_revision

router = APIRouter(prefix="/health", tags=["health"])
COMPONENTS = ("api", "database", "broker")


SECRET_QUERY = re.compile(r"([?&](?:password|passwd|pwd|pass|secret|token|key)=)[^&#]*", re.IGNORECASE)


def _redact(url: str) -> str:
    """URL without a password: neither user:password@ nor ?password= (libpq and redis-py read both)."""
    url = SECRET_QUERY.sub(r"\1***", url)
    if "@" in url and "://" in url:
        scheme, rest = url.split("://", 1)
        credentials, host = rest.rsplit("@", 1)
        return f"{scheme}://{credentials.split(':', 1)[0]}:***@{host}" if ":" in credentials else url
    return url


def check_components(request: Request, settings: Settings, celery: Celery) -> dict[str, Any]:
    """Database (reachable and at the head revision) and broker, with URLs and errors."""
    database: dict[str, Any] = {"url": _redact(settings.DATABASE_URL)}
    try:
        engine = request.app.state.engine
        with engine.connect() as conn:
            conn.execute(text("SELECT 1"))
        database.update(ok=True, revision=current_revision(engine), head=head_revision())
        database["ok"] = database["revision"] == database["head"]
    except Exception as exc:  # reported, not raised: this is the health check
        database.update(ok=False, error=f"{type(exc).__name__}: {exc}")
    broker: dict[str, Any] = {"url": _redact(settings.broker_url)}
    try:
        with celery.connection_for_write() as conn:
            conn.ensure_connection(max_retries=1, timeout=3)
        broker["ok"] = True
    except Exception as exc:
        broker.update(ok=False, error=f"{type(exc).__name__}: {exc}")
    ok = database["ok"] and broker["ok"]
    auth = "api_key" if request.app.state.api_keys else "open"
    return {"status": "ok" if ok else "degraded", "auth": auth, "api": {"ok": True}, "database": database, "broker": broker}


@router.get("/")
def read_health(request: Request, response: Response, settings: SettingsDep, celery: CeleryDep) -> dict[str, Any]:
    """200 when the database and the broker answer, 503 otherwise: ok or not per component and the names of
    those `down`, no details.

    `auth` is "api_key" when API_KEYS is set, "open" in open local mode (no key needed).
    URLs, revisions and errors are in /health/details, which needs a key.
    """
    health = check_components(request, settings, celery)
    response.status_code = 200 if health["status"] == "ok" else 503
    public = {name: {"ok": health[name]["ok"]} for name in COMPONENTS}
    down = [name for name in COMPONENTS if not health[name]["ok"]]
    return {"status": health["status"], "auth": health["auth"], "down": down} | public


@router.get("/details", dependencies=[Depends(require_operator)])
def read_health_details(request: Request, response: Response, settings: SettingsDep, celery: CeleryDep) -> dict[str, Any]:
    """The same check with each component's URL (password hidden), migration revision and error."""
    health = check_components(request, settings, celery)
    response.status_code = 200 if health["status"] == "ok" else 503
    return health
