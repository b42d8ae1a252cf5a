"""Alembic from Python: head revision, current revision, upgrade, and the start-up check."""

import logging

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Engine

from backend.app.core.config import REPO_ROOT

logger = logging.getLogger(__name__)

ALEMBIC_INI = REPO_ROOT / "alembic.ini"
MIGRATIONS_DIR = REPO_ROOT / "migrations"


class DatabaseNotMigrated(RuntimeError):
    """The database schema is not at Alembic's head and AUTO_MIGRATE is off."""


def alembic_config(database_url: str) -> Config:
    """Alembic Config for `database_url`, without reconfiguring the caller's logging."""
    config = Config(str(ALEMBIC_INI)) if ALEMBIC_INI.exists() else Config()
    config.set_main_option("script_location", str(MIGRATIONS_DIR))
    config.attributes["database_url"] = database_url
    config.attributes["configure_logger"] = False
    return config


def head_revision() -> str | None:
    """The newest revision in migrations/."""
    return ScriptDirectory(str(MIGRATIONS_DIR)).get_current_head()


def current_revision(engine: Engine) -> str | None:
    """The revision stamped in the database (None for an empty database)."""
    with engine.connect() as connection:
        return MigrationContext.configure(connection).get_current_revision()


def upgrade(database_url: str, revision: str = "head") -> None:
    """`alembic upgrade <revision>`."""
    command.upgrade(alembic_config(database_url), revision)


def downgrade(database_url: str, revision: str = "base") -> None:
    """`alembic downgrade <revision>`."""
    command.downgrade(alembic_config(database_url), revision)


def check_or_migrate(engine: Engine, database_url: str, auto_migrate: bool) -> str | None:
    """Bring the schema to head (auto_migrate) or raise DatabaseNotMigrated; returns the revision."""
    head = head_revision()
    current = current_revision(engine)
    if current == head:
        return current
    if not auto_migrate:
        raise DatabaseNotMigrated(
            f"database revision is {current!r} but the code expects {head!r}; "
            "run `alembic upgrade head` (or set AUTO_MIGRATE=true)"
        )
    logger.info("migrating database from %s to %s", current, head)
    upgrade(database_url, "head")
    return current_revision(engine)
