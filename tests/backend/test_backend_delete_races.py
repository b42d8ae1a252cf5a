"""Operations racing a DELETE of their study answer 404 or 409, never 500 (issue 22, item 4).

60 operations at once on one study (reads, PATCH, cancel, the front and its exports, and a few DELETEs among
them), repeated on fresh studies, on the real server and both databases. Before, PATCH, cancel and the front's
routes that lost the race raised StaleDataError or ObjectDeletedError: a 500.
"""

import asyncio
import itertools

import httpx

from backend.app.core.config import Settings
from backend.app.jobs import KINDS
from worker.job import run_job

API = "/api/v1"
ROUNDS, OPERATIONS = 5, 60
STUDY = {"variables": {"K_s": [10_000, 20_000]}, "scenarios": [{"kind": "step", "duration": 0.3}], "pop_size": 6, "n_gen": 2}
ALLOWED = {200, 202, 204, 404, 409}


def _operations(study: str) -> list[tuple[str, str, dict | None]]:
    one = f"/optimisations/{study}"
    mix = [("PATCH", one, {"notes": "racing"}), ("POST", f"{one}/cancel", None), ("GET", f"{one}/front", None),
           ("GET", f"{one}/front.csv", None), ("GET", f"{one}/front.json", None), ("GET", one, None),
           ("GET", f"{one}/progress", None), ("PATCH", one, {"name": "renamed"}), ("GET", f"{one}/front", None),
           ("DELETE", one, None)]
    return list(itertools.islice(itertools.cycle(mix), OPERATIONS))


async def _all_at_once(url: str, operations) -> list[tuple[str, str, int, str]]:
    async with httpx.AsyncClient(base_url=f"{url}{API}", timeout=60, limits=httpx.Limits(max_connections=None)) as client:
        async def one(method: str, path: str, body: dict | None):
            response = await client.request(method, path, json=body)
            return method, path, response.status_code, response.text[:200]
        return await asyncio.gather(*(one(*op) for op in operations))


def test_operations_racing_a_delete_answer_404_or_409(db_url, live_api):
    url = live_api(db_url)
    settings = Settings(_env_file=None, DATABASE_URL=db_url)
    kind = KINDS["optimisation"]
    for round_ in range(ROUNDS):
        study = httpx.post(f"{url}{API}/optimisations/", json=STUDY | {"seed": round_}, timeout=30).json()["id"]
        if round_ % 2 == 0:  # a finished study (its stored front), else a queued one (cancel ends it)
            assert run_job(kind, study, settings) == "done"
        results = asyncio.run(_all_at_once(url, _operations(study)))
        wrong = [r for r in results if r[2] not in ALLOWED]
        assert not wrong, f"round {round_}: {wrong}"
        assert any(code == 204 for _, _, code, _ in results), "no DELETE won"
        assert httpx.get(f"{url}{API}/optimisations/{study}", timeout=30).status_code == 404
