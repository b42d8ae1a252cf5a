"""The embedded broker: kombu's SQLAlchemy transport on a SQLite file, polling faster.

kombu's virtual transports sleep `polling_interval` (1 s) whenever a queue is empty, which
caps the embedded set-up at about one task a second; the SQLAlchemy transport passes every
transport option to `create_engine`, so the interval cannot be set as an option. Hence this
subclass. Delivered messages stay in `kombu_message` with visible = false and are never read
again; `purge_delivered` deletes them.
"""

from kombu.transport import sqlalchemy
from sqlalchemy import create_engine, inspect, text

SCHEME = "sqla+"


class Transport(sqlalchemy.Transport):
    """SQLAlchemy transport polling every 0.2 s."""

    polling_interval = 0.2


TRANSPORT = f"{__name__}:Transport"


def is_embedded(url: str) -> bool:
    """True for a `sqla+<sqlalchemy url>` broker URL."""
    return url.startswith(SCHEME)


def purge_delivered(url: str) -> int:
    """Delete messages already handed to a worker (they are never read again); returns how many."""
    engine = create_engine(url.removeprefix(SCHEME))
    try:
        if "kombu_message" not in inspect(engine).get_table_names():
            return 0
        with engine.begin() as conn:
            return conn.execute(text("DELETE FROM kombu_message WHERE visible = :f"), {"f": False}).rowcount
    finally:
        engine.dispose()
