"""simulations.cancel_requested: every job kind has the shared job columns (backend.app.models.JobMixin)

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-14
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0003"
down_revision: str | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Existing simulations were never cancelled."""
    with op.batch_alter_table("simulations", schema=None) as batch_op:
        batch_op.add_column(sa.Column("cancel_requested", sa.Boolean(), server_default=sa.false(), nullable=False))


def downgrade() -> None:
    """Simulations lose their cancel flag."""
    with op.batch_alter_table("simulations", schema=None) as batch_op:
        batch_op.drop_column("cancel_requested")
