"""Alembic: empty -> head -> base on SQLite and PostgreSQL; the models match the migrations."""

import subprocess
import sys
from pathlib import Path

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import inspect

from backend.app.core.db import create_db_engine
from backend.app.core.migrate import (
    DatabaseNotMigrated,
    check_or_migrate,
    current_revision,
    downgrade,
    head_revision,
    upgrade,
)
from backend.app.jobs import Base  # every job kind's tables

REPO = Path(__file__).resolve().parents[2]
TABLES = {"optimisations", "optimisation_progress", "pareto_solutions", "simulations"}


def test_upgrade_to_head_and_downgrade_to_base(db_url):
    engine = create_db_engine(db_url)
    try:
        assert current_revision(engine) is None
        upgrade(db_url)
        assert current_revision(engine) == head_revision()
        assert TABLES <= set(inspect(engine).get_table_names())
        with engine.connect() as conn:
            diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
        assert diff == [], f"models and migrations differ: {diff}"
        downgrade(db_url)
        assert current_revision(engine) is None
        assert not TABLES & set(inspect(engine).get_table_names())
    finally:
        engine.dispose()


def test_startup_check_refuses_or_migrates(db_url):
    engine = create_db_engine(db_url)
    try:
        with pytest.raises(DatabaseNotMigrated, match="alembic upgrade head"):
            check_or_migrate(engine, db_url, auto_migrate=False)
        assert check_or_migrate(engine, db_url, auto_migrate=True) == head_revision()
        assert check_or_migrate(engine, db_url, auto_migrate=False) == head_revision()
    finally:
        engine.dispose()


def test_alembic_command_line_reads_database_url(tmp_path):
    url = f"sqlite:///{tmp_path / 'sub' / 'cli.db'}"
    env = {"DATABASE_URL": url, "PATH": str(Path(sys.executable).parent)}
    alembic = [sys.executable, "-m", "alembic", "-c", str(REPO / "alembic.ini")]
    subprocess.run([*alembic, "upgrade", "head"], cwd=tmp_path, env=env, check=True, capture_output=True)
    out = subprocess.run([*alembic, "current"], cwd=tmp_path, env=env, check=True, capture_output=True, text=True)
    assert head_revision() in out.stdout
    subprocess.run([*alembic, "downgrade", "base"], cwd=tmp_path, env=env, check=True, capture_output=True)
