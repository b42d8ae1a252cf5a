"""job owner (API key name), heartbeat and enqueue times, simulation attempts

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

TABLES = ("optimisations", "simulations")


def upgrade() -> None:
    """Existing jobs get the open-mode owner '' and no heartbeat."""
    for table in TABLES:
        with op.batch_alter_table(table, schema=None) as batch_op:
            batch_op.add_column(sa.Column("owner", sa.String(length=64), server_default="", nullable=False))
            batch_op.add_column(sa.Column("heartbeat_at", sa.DateTime(timezone=True), nullable=True))
            batch_op.add_column(sa.Column("enqueued_at", sa.DateTime(timezone=True), nullable=True))
            if table == "simulations":
                batch_op.add_column(sa.Column("attempts", sa.Integer(), server_default="0", nullable=False))
            batch_op.create_index(batch_op.f(f"ix_{table}_owner"), ["owner"], unique=False)


def downgrade() -> None:
    """Drop the columns again (owners are forgotten)."""
    for table in TABLES:
        with op.batch_alter_table(table, schema=None) as batch_op:
            batch_op.drop_index(batch_op.f(f"ix_{table}_owner"))
            if table == "simulations":
                batch_op.drop_column("attempts")
            batch_op.drop_column("enqueued_at")
            batch_op.drop_column("heartbeat_at")
            batch_op.drop_column("owner")
