"""uvicorn's HTTP/1.1 protocol with a deadline for reading each request (slow clients).

uvicorn closes an idle keep-alive connection after --timeout-keep-alive s, but a client
that sends half a request line, a few header bytes at a time, or a body slower than it
announced holds its socket and its share of the server forever (seen: 500 such sockets
still open after 45 s). Here every request must arrive whole (request line, headers and
body) within REQUEST_READ_TIMEOUT s of its first byte, or of the connection's opening;
otherwise the connection is closed. Use it with `uvicorn --http backend.app.core.server:TimedH11Protocol`
(scripts/run.py and docker-compose.yml do).
"""

import asyncio
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol

from backend.app.core.config import get_settings


class TimedH11Protocol(H11Protocol):
    """H11Protocol that closes a connection whose request is not read in time."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.read_timeout = get_settings().REQUEST_READ_TIMEOUT
        self.read_deadline: asyncio.TimerHandle | None = None

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._arm()  # a client that connects and sends nothing at all

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        if self.conn.their_state in (h11.IDLE, h11.SEND_BODY):  # a request (still) on its way
            self._arm()
        else:
            self._disarm()

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)

    def on_response_complete(self) -> None:
        self._disarm()  # from here the keep-alive timeout watches the idle connection
        super().on_response_complete()

    def _arm(self) -> None:
        if self.read_deadline is None and not self.transport.is_closing():
            self.read_deadline = self.loop.call_later(self.read_timeout, self._timed_out)

    def _disarm(self) -> None:
        if self.read_deadline is not None:
            self.read_deadline.cancel()
            self.read_deadline = None

    def _timed_out(self) -> None:
        self.read_deadline = None
        if self.conn.their_state in (h11.IDLE, h11.SEND_BODY) and not self.transport.is_closing():
            self.logger.info("closing a connection whose request took over %s s to arrive", self.read_timeout)
            self.transport.close()
