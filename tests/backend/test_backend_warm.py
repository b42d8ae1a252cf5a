"""The API loads the static solvers its validation runs at start-up, in a thread, not in the first request."""

import subprocess
import sys

CHECK = """
import sys, time
from fastapi.testclient import TestClient
from backend.app.core.config import Settings
from backend.app.main import create_app
from wheelchair import compiled
folder = sys.argv[1]
settings = Settings(_env_file=None, DATABASE_URL=f"sqlite:///{folder}/wheelchair.db", REDIS_URL=None,
                    CELERY_BROKER_URL=None, EMBEDDED_BROKER_URL=f"sqla+sqlite:///{folder}/broker.db",
                    FRONTEND_DIR=f"{folder}/no-frontend")
solvers = [getattr(compiled, name) for name in ("rest_residuals", "pitch_rest_residuals", "pitch_wheelbases",
                                                "newton_steps", "newton_probes", "newton_advance")]
assert not any(f.signatures for f in solvers)  # nothing loaded before the app starts
with TestClient(create_app(settings)):
    for _ in range(600):  # no request made
        if all(f.signatures for f in solvers):
            print("warm")
            break
        time.sleep(0.1)
"""


def test_the_api_warms_its_validations_static_solvers_without_a_request(tmp_path):
    done = subprocess.run([sys.executable, "-c", CHECK, str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "warm", done.stdout + done.stderr
