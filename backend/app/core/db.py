"""Engine and session factory; SQLite gets WAL, a busy timeout and foreign keys."""

from functools import lru_cache

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.orm import Session, sessionmaker


CONNECT_TIMEOUT_S = 5


def _sqlite_pragmas(dbapi_connection, _record) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA busy_timeout=30000")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.close()


def create_db_engine(url: str) -> Engine:
    """A new engine for `url`; SQLite connections are shared across threads and wait on locks."""
    if url.startswith("sqlite"):
        engine = create_engine(url, connect_args={"check_same_thread": False, "timeout": 30})
        event.listen(engine, "connect", _sqlite_pragmas)
        return engine
    # a server that does not answer (down, restarting) is given up after CONNECT_TIMEOUT_S, not the OS's minutes
    return create_engine(url, pool_pre_ping=True, connect_args={"connect_timeout": CONNECT_TIMEOUT_S})


@lru_cache
def get_engine(url: str) -> Engine:
    """The process-wide engine for `url`."""
    return create_db_engine(url)


@lru_cache
def get_sessionmaker(url: str) -> sessionmaker[Session]:
    """The process-wide session factory for `url`."""
    return sessionmaker(bind=get_engine(url), expire_on_commit=False)
