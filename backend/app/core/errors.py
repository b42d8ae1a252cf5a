"""Database errors as answers: a job deleted under a request is a 404, a database that cannot be reached a 503.

Without these a request that lost a race with a DELETE (StaleDataError: its UPDATE matched no row;
ObjectDeletedError: its row was gone when an attribute was loaded) and every request during a database
outage answered a plain-text 500. The answers are JSON like every other error, and say nothing of the
SQL, its parameters or the server (issue 22).
"""

import logging

from fastapi import Request
from fastapi.responses import JSONResponse
from sqlalchemy import exc as sa_exc
from sqlalchemy.orm import exc as orm_exc

logger = logging.getLogger(__name__)

RETRY_AFTER_S = 5  # what a 503 asks the client to wait: about a database restart's or failover's time

# deleted while the request ran
GONE = (orm_exc.StaleDataError, orm_exc.ObjectDeletedError)
# the database cannot be reached or dropped the connection (OperationalError: refused, terminated, restarting,
# SQLite's lock wait timed out; InterfaceError: a closed connection; TimeoutError: no pooled connection in time)
UNAVAILABLE = (sa_exc.OperationalError, sa_exc.InterfaceError, sa_exc.TimeoutError)


async def gone_meanwhile(request: Request, _exc: Exception) -> JSONResponse:
    """404: the job was deleted while this request ran."""
    return JSONResponse(status_code=404, content={"detail": f"{request.url.path} was deleted while this request ran"})


async def database_unavailable(request: Request, exc: Exception) -> JSONResponse:
    """503 with Retry-After: the database is down or restarting; the request may be sent again."""
    logger.warning("%s %s: database unavailable (%s)", request.method, request.url.path, type(exc).__name__)
    return JSONResponse(status_code=503, headers={"Retry-After": str(RETRY_AFTER_S)},
                        content={"detail": f"the database is unavailable; try again in {RETRY_AFTER_S} s "
                                 "(GET /api/v1/health/ says which component is down)"})


def is_transient(exc: BaseException) -> bool:
    """A database error that another try may not meet: a lost connection, a restart, a serialisation failure
    or deadlock (PostgreSQL SQLSTATE 40001, 40P01), SQLite's busy database."""
    if isinstance(exc, sa_exc.DBAPIError) and exc.connection_invalidated:
        return True
    if isinstance(exc, (sa_exc.InterfaceError, sa_exc.TimeoutError)):
        return True
    if isinstance(exc, sa_exc.DBAPIError):
        code = getattr(exc.orig, "sqlstate", None) or getattr(exc.orig, "pgcode", None)
        if code in {"40001", "40P01"} or (code or "").startswith(("08", "57P")):  # connection, admin shutdown
            return True
        return isinstance(exc, sa_exc.OperationalError)
    return False
