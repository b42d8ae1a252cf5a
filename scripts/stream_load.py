"""Many event streams at once against a fresh API (loopback), with /health probed meanwhile (issue 13, item 3).

    python scripts/stream_load.py --streams 1000 --keys 100 --seconds 15

Starts the API as `make run` does (no worker: every job stays queued, so every stream stays
open) on a throwaway SQLite database, makes one queued simulation per key, opens the streams
spread over the keys, and prints how they were answered and how long /health took each second.
"""

import argparse
import selectors
import socket
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parent))
import local_service  # noqa: E402  (scripts/, beside this file)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--streams", type=int, default=1000)
    parser.add_argument("--keys", type=int, default=100)
    parser.add_argument("--seconds", type=float, default=15.0, help="how long the streams stay open")
    parser.add_argument("--port", type=int, default=8791)
    args = parser.parse_args()
    keys = [f"secret{i}" for i in range(args.keys)]
    url = f"http://127.0.0.1:{args.port}"
    with tempfile.TemporaryDirectory() as tmp:
        proc, _ = local_service.start_api(Path(tmp), args.port, API_KEYS=",".join(f"k{i}:{key}" for i, key in enumerate(keys)))
        try:
            paths = {}
            for key in keys:
                r = httpx.post(f"{url}/api/v1/simulations/", json={"scenario": {"kind": "step"}},
                               headers={"Authorization": f"Bearer {key}"})
                assert r.status_code == 202, r.text
                paths[key] = f"/api/v1/simulations/{r.json()['id']}/events"
            selector = selectors.DefaultSelector()
            started = time.monotonic()
            for i in range(args.streams):
                key = keys[i % len(keys)]
                sock = socket.create_connection(("127.0.0.1", args.port))
                sock.setblocking(False)
                sock.sendall(f"GET {paths[key]} HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer {key}\r\n\r\n".encode())
                selector.register(sock, selectors.EVENT_READ)
            answered: dict[socket.socket, tuple[str, float]] = {}
            probes: list[float | None] = []
            next_probe = started
            while time.monotonic() - started < args.seconds:
                for key_, _ in selector.select(timeout=0.1):
                    sock = key_.fileobj
                    chunk = sock.recv(4096)  # type: ignore[union-attr]
                    if sock not in answered and chunk.startswith(b"HTTP/1.1 "):
                        answered[sock] = (chunk.split(b" ", 2)[1].decode(), time.monotonic() - started)  # type: ignore[index]
                if time.monotonic() >= next_probe:
                    t0 = time.monotonic()
                    try:
                        httpx.get(f"{url}/api/v1/health/", timeout=5)
                        probes.append(time.monotonic() - t0)
                    except httpx.HTTPError:
                        probes.append(None)
                    next_probe = time.monotonic() + 1.0
            print(f"{args.streams} streams over {args.keys} keys: answers {dict(Counter(s for s, _ in answered.values()))}, "
                  f"{args.streams - len(answered)} without a first byte after {args.seconds:g} s; "
                  f"last first byte at {max((t for _, t in answered.values()), default=0):.1f} s")
            print("/health each second (ms): " + " ".join("timeout" if p is None else f"{p * 1000:.0f}" for p in probes))
            for key_ in list(selector.get_map().values()):
                key_.fileobj.close()  # type: ignore[union-attr]
        finally:
            proc.terminate()
            proc.wait(timeout=20)


if __name__ == "__main__":
    main()
