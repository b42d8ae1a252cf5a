"""The per-key limits hold under concurrent submissions (issue 13, item 1), on the real server and both databases.

Each submission runs in its own thread on its own connection, released together by a barrier;
the server is uvicorn as `make run` starts it (its thread pool runs up to 40 requests at once).
"""

import threading
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

import httpx

API = "/api/v1"
LIMITS = {"studies": 4, "simulations": 10}
SUBMISSIONS = 60  # of each kind, all at once
BODIES = {
    "optimisations": {"pop_size": 12, "n_gen": 4, "variables": {"K_s": [10000, 20000]}},
    "simulations": {"scenario": {"kind": "step", "duration": 0.5}},
}


def _submit_all_at_once(url: str, submissions: list[tuple[str, str]]) -> list[httpx.Response]:
    """POST every (path, key) at the same instant; the responses in order."""
    barrier = threading.Barrier(len(submissions))

    def submit(item: tuple[str, str]) -> httpx.Response:
        path, key = item
        with httpx.Client(base_url=f"{url}{API}", headers={"Authorization": f"Bearer {key}"}, timeout=120) as client:
            client.get("/defaults/objectives")  # connected before the barrier (kept alive)
            barrier.wait()
            return client.post(f"/{path}/", json=BODIES[path])

    with ThreadPoolExecutor(len(submissions)) as pool:
        return list(pool.map(submit, submissions))


def test_the_per_key_limits_are_exact_under_concurrent_submissions(db_url, live_api):
    url = live_api(db_url, API_KEYS="alice:ka,bob:kb", MAX_ACTIVE_STUDIES_PER_KEY=LIMITS["studies"],
                   MAX_ACTIVE_SIMULATIONS_PER_KEY=LIMITS["simulations"],
                   KEEP_ALIVE_TIMEOUT=120)  # the first connections wait at the barrier for the last
    submissions = [(path, "ka") for path in BODIES for _ in range(SUBMISSIONS)] + [("optimisations", "kb")] * 2
    responses = _submit_all_at_once(url, submissions)
    outcome = {path: Counter() for path in BODIES}
    for (path, key), r in zip(submissions, responses):
        if key == "ka":
            outcome[path][r.status_code] += 1
        else:
            assert r.status_code == 202, f"another key's submissions are not held back: {r.text}"
        if r.status_code == 429:
            assert "MAX_ACTIVE_" in r.json()["detail"] and r.headers["retry-after"]
    assert outcome["optimisations"] == {202: LIMITS["studies"], 429: SUBMISSIONS - LIMITS["studies"]}, outcome
    assert outcome["simulations"] == {202: LIMITS["simulations"], 429: SUBMISSIONS - LIMITS["simulations"]}, outcome
    with httpx.Client(base_url=f"{url}{API}", headers={"Authorization": "Bearer ka"}) as client:
        assert client.get("/optimisations/").json()["count"] == LIMITS["studies"]
        assert client.get("/simulations/").json()["count"] == LIMITS["simulations"]
