"""pareto_solutions: each front design's constraint values, feasibility and per-scenario metrics

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-14
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0005"
down_revision: str | None = "0004"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Null on the fronts stored before scenario sets (no constraints, one unnamed scenario)."""
    with op.batch_alter_table("pareto_solutions") as batch:
        batch.add_column(sa.Column("g", sa.JSON(), nullable=True))
        batch.add_column(sa.Column("feasible", sa.Boolean(), nullable=True))
        batch.add_column(sa.Column("metrics", sa.JSON(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("pareto_solutions") as batch:
        batch.drop_column("metrics")
        batch.drop_column("feasible")
        batch.drop_column("g")
