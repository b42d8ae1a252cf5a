"""job_quotas: a row per (owner, kind) that serialises a key's submissions of a kind (atomic limits)

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-15
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004"
down_revision: str | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Rows are made on a key's first submission of a kind."""
    op.create_table(
        "job_quotas",
        sa.Column("owner", sa.String(length=64), nullable=False),
        sa.Column("kind", sa.String(length=32), nullable=False),
        sa.Column("submissions", sa.Integer(), server_default="0", nullable=False),
        sa.PrimaryKeyConstraint("owner", "kind", name=op.f("pk_job_quotas")),
    )


def downgrade() -> None:
    """Drop the quota rows (the limits are then checked without a lock)."""
    op.drop_table("job_quotas")
