"""docker-compose.yml: structure, health checks, every command points at a real entry point."""

import importlib
import importlib.util
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
COMPOSE = REPO / "docker-compose.yml"


@pytest.fixture(scope="module")
def compose() -> dict:
    return yaml.safe_load(COMPOSE.read_text())


def test_services_present(compose):
    assert {"postgres", "redis", "migrate", "api", "worker"} <= set(compose["services"])


def test_health_checks(compose):
    services = compose["services"]
    for name in ("postgres", "redis", "api", "worker"):
        assert "test" in services[name]["healthcheck"], name


def test_start_order(compose):
    services = compose["services"]
    assert services["migrate"]["depends_on"]["postgres"]["condition"] == "service_healthy"
    for name in ("api", "worker"):
        depends = services[name]["depends_on"]
        assert depends["migrate"]["condition"] == "service_completed_successfully"
        assert depends["redis"]["condition"] == "service_healthy"


def test_worker_is_scalable(compose):
    for name in ("worker", "evaluator"):
        service = compose["services"][name]
        assert "container_name" not in service and "ports" not in service


def test_evaluators_take_only_evaluations_and_the_studies_send_them_chunks(compose):
    """`--scale evaluator=N`: one study's generations over N evaluators (issue 21)."""
    from backend.app.core.config import Settings
    from scripts.run import evaluator_commands

    services = compose["services"]
    native = evaluator_commands(Settings(_env_file=None), 1)["evaluator-1"]
    command = services["evaluator"]["command"]
    assert command[:command.index("-n")] == native[2:native.index("-n")]  # -Q evaluations, nothing else
    assert services["evaluator"]["environment"]["NUMBA_NUM_THREADS"] == "1"
    assert services["evaluator"]["environment"]["REDIS_URL"] == services["worker"]["environment"]["REDIS_URL"]
    assert services["worker"]["environment"]["EVALUATION_CHUNKS"].startswith("${EVALUATION_CHUNKS:-")


def test_app_services_use_postgres_and_redis(compose):
    for name in ("migrate", "api", "worker"):
        env = compose["services"][name]["environment"]
        assert env["DATABASE_URL"].startswith("postgresql+psycopg://")
        assert env["REDIS_URL"].startswith("redis://redis:")


def test_build_context_has_a_dockerfile(compose):
    for name, service in compose["services"].items():
        if "build" in service:
            build = service["build"]
            context = REPO / (build if isinstance(build, str) else build.get("context", "."))
            dockerfile = "Dockerfile" if isinstance(build, str) else build.get("dockerfile", "Dockerfile")
            assert (context / dockerfile).is_file(), name


def _module_attr(spec: str):
    module, _, attr = spec.partition(":")
    mod = importlib.import_module(module)
    return getattr(mod, attr) if attr else mod


def test_commands_point_at_real_entry_points(compose):
    services = compose["services"]
    migrate = services["migrate"]["command"]
    assert migrate[0] == "alembic" and "upgrade" in migrate
    assert (REPO / migrate[migrate.index("-c") + 1]).is_file()
    assert (REPO / "migrations" / "env.py").is_file()

    api = services["api"]["command"]
    assert api[0] == "uvicorn"
    assert _module_attr(api[1]).__class__.__name__ == "FastAPI"
    assert _module_attr(api[api.index("--http") + 1]).__name__ == "TimedH11Protocol"

    celery_app = _module_attr("worker.celery_app:celery_app")
    celery_app.loader.import_default_modules()
    kinds = _module_attr("backend.app.jobs:KINDS").values()
    assert {kind.task for kind in kinds} <= set(celery_app.tasks)
    consumed = []
    for name in ("worker", "worker-simulations"):
        worker = services[name]["command"]
        assert worker[0] == "celery" and worker[worker.index("-A") + 1] == "worker.celery_app"
        consumed += worker[worker.index("-Q") + 1].split(",")
    # a queue each (no simulation behind a study), and every kind's queue consumed
    assert sorted(consumed) == sorted({kind.queue for kind in kinds}) == ["optimisations", "simulations"]
    for name in ("alembic", "uvicorn", "celery"):
        assert importlib.util.find_spec(name) is not None, name


def test_docker_compose_config():
    docker = shutil.which("docker")
    if docker is None:
        pytest.skip("no docker client")
    for cmd in ([docker, "compose"], [shutil.which("docker-compose") or "docker-compose"]):
        try:
            probe = subprocess.run([*cmd, "version"], capture_output=True, text=True, timeout=30)
        except FileNotFoundError:
            continue
        if probe.returncode == 0:
            out = subprocess.run([*cmd, "-f", str(COMPOSE), "config", "-q"], capture_output=True, text=True, timeout=60)
            assert out.returncode == 0, out.stderr
            return
    pytest.skip("docker compose plugin not installed (docker client present, compose not)")


def test_compose_runs_what_make_run_runs(compose):
    """The compose file's API and worker commands are scripts/run.py's, less the interpreter and the address."""
    from backend.app.core.config import Settings
    from scripts.run import commands

    native = commands(Settings(_env_file=None, API_HOST="0.0.0.0", API_PORT=8000))
    services = compose["services"]
    assert services["api"]["command"] == native["api"][2:]
    assert services["worker"]["command"] == native["worker-optimisations"][2:]
    assert services["worker-simulations"]["command"] == native["worker-simulations"][2:]
