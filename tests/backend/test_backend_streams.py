"""Caps on open event streams (issue 13, item 3): per key and in total, with /health answering within 1 s.

The real server (uvicorn as `make run` starts it) with the default caps, on SQLite: eleven keys,
each with a queued simulation (no worker, so every stream stays open).
"""

import socket
import time

import httpx

from backend.app.core.config import Settings

API = "/api/v1"
DEFAULTS = Settings(_env_file=None)
PER_KEY, TOTAL = DEFAULTS.MAX_EVENT_STREAMS_PER_KEY, DEFAULTS.MAX_EVENT_STREAMS
KEYS = TOTAL // PER_KEY + 1  # enough to reach the total cap, and one more


def _open_stream(port: int, path: str, key: str) -> tuple[socket.socket, int, bytes]:
    """A raw connection asking for an event stream: the socket, the status and what came with the headers."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=20)
    sock.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer {key}\r\n"
                 "Accept: text/event-stream\r\n\r\n".encode())
    data = b""

    def complete() -> bool:  # a 200 up to its first event; anything else with its whole body
        head, _, body = data.partition(b"\r\n\r\n")
        if not _:
            return False
        if head.startswith(b"HTTP/1.1 200"):
            return b"event: status" in body
        length = next(int(line.split(b":")[1]) for line in head.split(b"\r\n") if line.lower().startswith(b"content-length"))
        return len(body) >= length

    while not complete():
        chunk = sock.recv(65536)
        assert chunk, f"closed after {data!r}"
        data += chunk
    return sock, int(data.split(b" ", 2)[1]), data


def test_event_streams_are_capped_and_health_answers(tmp_path, live_api):
    keys = [f"s{i}" for i in range(KEYS)]
    url = live_api(f"sqlite:///{tmp_path / 'w.db'}", API_KEYS=",".join(f"k{i}:{key}" for i, key in enumerate(keys)))
    port = int(url.rsplit(":", 1)[1])
    streams: dict[str, str] = {}
    for key in keys:
        r = httpx.post(f"{url}{API}/simulations/", json={"scenario": {"kind": "step"}},
                       headers={"Authorization": f"Bearer {key}"})
        assert r.status_code == 202, r.text
        streams[key] = f"{API}/simulations/{r.json()['id']}/events"
    open_socks: dict[str, list[socket.socket]] = {key: [] for key in keys}
    try:
        for key in keys[:-1]:  # PER_KEY streams for each key but the last: TOTAL in all
            for _ in range(PER_KEY):
                sock, status, data = _open_stream(port, streams[key], key)
                assert status == 200, data
                open_socks[key].append(sock)
        sock, status, data = _open_stream(port, streams[keys[0]], keys[0])
        sock.close()
        assert status == 429 and f"MAX_EVENT_STREAMS_PER_KEY={PER_KEY}".encode() in data, data
        assert b"retry-after" in data.lower()
        sock, status, data = _open_stream(port, streams[keys[-1]], keys[-1])
        sock.close()
        assert status == 429 and f"MAX_EVENT_STREAMS={TOTAL}".encode() in data, data

        slowest = 0.0
        for _ in range(10):  # with every stream open and polling the database
            started = time.monotonic()
            assert httpx.get(f"{url}{API}/health/", timeout=5).status_code == 200
            slowest = max(slowest, time.monotonic() - started)
            time.sleep(0.3)
        print(f"/health with {TOTAL} open event streams: slowest of 10 probes {slowest * 1000:.0f} ms")
        assert slowest < 1.0

        open_socks[keys[1]].pop().close()  # a stream ends: its slot is free again
        deadline = time.monotonic() + 5
        while True:
            sock, status, data = _open_stream(port, streams[keys[-1]], keys[-1])
            open_socks[keys[-1]].append(sock)
            if status == 200 or time.monotonic() > deadline:
                break
            time.sleep(0.2)
        assert status == 200, data
    finally:
        for socks in open_socks.values():
            for sock in socks:
                sock.close()
