"""Browser tests: Debian's Chromium driven by Playwright against a real API and a real Celery worker.

The service is started with the integration tests' runner (`Service` in tests/integration/conftest.py:
uvicorn and a Celery worker as subprocesses) on a SQLite database and the embedded SQLite broker, so
no Redis or PostgreSQL is needed, and it serves the real frontend/ at "/".

Chromium: `apt-get install chromium` (Playwright cannot download browsers here). Without it these tests
skip, or fail when REQUIRE_SERVICES=1 (CI). Screenshots go to test-artifacts/ (git-ignored).
"""

import contextlib
import importlib.util
import os
import re
import uuid
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "test-artifacts"
CHROMIUM = os.environ.get("CHROMIUM_PATH", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
]
LAPTOP = {"width": 1366, "height": 768}
# Chromium logs every 4xx answer as a console error; the dashboard handles these (401 = key box, 422 = field errors).
EXPECTED_HTTP_ERROR = re.compile(r"Failed to load resource: the server responded with a status of (401|404|409|422)\b")


def _integration_runner():
    """tests/integration/conftest.py as a plain module (for its Service class; its fixtures stay there)."""
    spec = importlib.util.spec_from_file_location("_integration_runner", REPO / "tests" / "integration" / "conftest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _unavailable(message: str):
    if os.environ.get("REQUIRE_SERVICES") == "1":
        pytest.fail(message)
    pytest.skip(message)


@pytest.fixture(scope="session")
def browser():
    """One headless Chromium for the session."""
    if not Path(CHROMIUM).is_file():
        _unavailable(f"Chromium not found at {CHROMIUM}: install it with `apt-get install -y chromium` (or set CHROMIUM_PATH)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@contextlib.contextmanager
def running_dashboard(tmp: Path, python_path: tuple[Path, ...] = (), **extra_env: str):
    """API (serving frontend/) + worker on SQLite and the embedded broker in `tmp`, `python_path` first on
    their PYTHONPATH; stopped on exit."""
    env = {k: v for k, v in os.environ.items() if k not in {"REDIS_URL", "CELERY_BROKER_URL", "DATABASE_URL", "FRONTEND_DIR", "API_KEYS"}}
    env.update(
        DATABASE_URL=f"sqlite:///{tmp / 'wheelchair.db'}",
        EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp / 'broker.db'}",
        QUEUE_PREFIX=f"e2e{uuid.uuid4().hex[:6]}-",
        FRONTEND_DIR=str(REPO / "frontend"),
        SSE_POLL_INTERVAL="0.1",
        CHECKPOINT_INTERVAL="0.1",  # the worker's writes (progress, live front): often, so live views move
        PYTHONPATH=os.pathsep.join(filter(None, [*map(str, python_path), str(REPO), os.environ.get("PYTHONPATH")])),
        PYTHONUNBUFFERED="1",
        OPERATOR_KEY=f"operator-{uuid.uuid4().hex}",  # the Service's health check reads /health/details with it
        **extra_env,
    )
    service = _integration_runner().Service(env, tmp)
    try:
        service.start_api()
        service.start_worker()
        yield service
    finally:
        service.stop()


@pytest.fixture(scope="module")
def dashboard(tmp_path_factory):
    """The service in open local mode (no API keys), for one test module."""
    with running_dashboard(tmp_path_factory.mktemp("dashboard")) as service:
        yield service


@pytest.fixture(scope="module")
def ramp_dashboard(tmp_path_factory):
    """The service with the scenario kind of tests/kinds/ramp.py declared in its processes (sitecustomize.py)."""
    with running_dashboard(tmp_path_factory.mktemp("dashboard-kinds"), python_path=(REPO / "tests" / "kinds",)) as service:
        yield service


@pytest.fixture(scope="module")
def keyed_dashboard(tmp_path_factory):
    """The service with API_KEYS set (owners alice and bob); `service.keys` maps owner -> key."""
    keys = {"alice": "alice-secret-key", "bob": "bob-secret-key"}
    api_keys = ",".join(f"{name}:{key}" for name, key in keys.items())
    with running_dashboard(tmp_path_factory.mktemp("dashboard-keys"), API_KEYS=api_keys) as service:
        service.keys = keys
        yield service


@pytest.fixture
def page(browser, request):
    """A fresh page at laptop size; fails the test on any uncaught page error or console error."""
    context = browser.new_context(viewport=LAPTOP)
    page = context.new_page()
    problems: list[str] = []
    page.on("pageerror", lambda error: problems.append(f"page error: {error}"))
    page.on("console", lambda m: m.type == "error" and not EXPECTED_HTTP_ERROR.match(m.text) and problems.append(f"console error: {m.text}"))
    page.set_default_timeout(30_000)
    yield page
    ARTIFACTS.mkdir(exist_ok=True)
    report = getattr(request.node, "rep_call", None)
    if report is not None and report.failed:
        page.screenshot(path=ARTIFACTS / f"failed-{request.node.name}.png", full_page=True)
    context.close()
    assert not problems, "\n".join(problems)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Expose each phase's report on the test item (page uses it to screenshot failures)."""
    outcome = yield
    report = outcome.get_result()
    setattr(item, f"rep_{report.when}", report)
