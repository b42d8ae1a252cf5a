"""A failed job's stored error names the kind of failure, never the SQL, its parameters or a server path (issue 22)."""

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.exc import SQLAlchemyError

from worker.job import _reason


def test_a_database_error_is_stored_without_its_sql_or_parameters(tmp_path):
    engine = create_engine(f"sqlite:///{tmp_path / 'r.db'}")
    with engine.begin() as conn:
        conn.execute(text("CREATE TABLE t (id TEXT PRIMARY KEY)"))
        conn.execute(text("INSERT INTO t VALUES ('secret-id')"))
    with pytest.raises(SQLAlchemyError) as caught, engine.begin() as conn:
        conn.execute(text("INSERT INTO t VALUES (:id)"), {"id": "secret-id"})
    assert "INSERT" in str(caught.value)  # what SQLAlchemy's own text holds
    reason = _reason(caught.value)
    assert reason == "database error (IntegrityError)"


def test_paths_are_taken_out_of_other_errors():
    reason = _reason(FileNotFoundError(2, "No such file", "/srv/app/data/cache/k.npz"))
    assert "/srv" not in reason and "<path>" in reason and reason.startswith("FileNotFoundError")
    assert _reason(ValueError("K_s = -1 N/m is below 0")) == "ValueError: K_s = -1 N/m is below 0"
