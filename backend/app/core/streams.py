"""Caps on open event streams (Server-Sent Events), per key and in total, in this API process.

Each open stream polls the database every SSE_POLL_INTERVAL s from the thread pool that every
sync route shares: 1000 streams left 300 with no first byte after 30 s and /health timing out.
A stream takes a slot before its response starts and gives it back when the response ends,
however it ends (finished job, client gone, server shutdown); beyond the caps the answer is 429.
"""

from collections import Counter
from typing import Any

from fastapi import HTTPException, status
from sse_starlette.sse import EventSourceResponse
from starlette.types import Receive, Scope, Send


class StreamSlots:
    """Open streams per owner and in total, against MAX_EVENT_STREAMS_PER_KEY and MAX_EVENT_STREAMS."""

    def __init__(self, per_key: int, total: int):
        self.per_key, self.total = per_key, total
        self.open: Counter[str] = Counter()

    def take(self, owner: str) -> None:
        """Count a new stream of `owner`, or refuse it with a 429 naming the cap reached.

        Called on the event loop with no await in between check and count, so it is atomic.
        """
        if self.open[owner] >= self.per_key:
            self._refuse(f"this key already has {self.open[owner]} open event streams, the limit "
                         f"MAX_EVENT_STREAMS_PER_KEY={self.per_key}")
        if sum(self.open.values()) >= self.total:
            self._refuse(f"the service already has {self.total} open event streams, the limit MAX_EVENT_STREAMS={self.total}")
        self.open[owner] += 1

    def give_back(self, owner: str) -> None:
        """A stream of `owner` has ended."""
        self.open[owner] -= 1
        if self.open[owner] <= 0:
            del self.open[owner]

    @staticmethod
    def _refuse(reason: str) -> None:
        raise HTTPException(
            status_code=status.HTTP_429_TOO_MANY_REQUESTS,
            detail=f"{reason}; close one, or poll the job (GET its URL) instead",
            headers={"Retry-After": "10"},
        )


class SlotStreamResponse(EventSourceResponse):
    """An event stream that gives its slot back when it ends, however it ends."""

    def __init__(self, *args: Any, slots: StreamSlots, owner: str, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.slots, self.owner = slots, owner

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            self.slots.give_back(self.owner)
