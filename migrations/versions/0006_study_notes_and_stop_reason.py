"""optimisations: notes (free text a user writes on a study) and stop_reason (why its run ended);
simulations: label (where a run came from, e.g. a study's design)

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-14
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0006"
down_revision: str | None = "0005"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Both null on studies stored before: no notes; the reason is then read from the stored result, if any."""
    with op.batch_alter_table("optimisations") as batch:
        batch.add_column(sa.Column("notes", sa.Text(), nullable=True))
        batch.add_column(sa.Column("stop_reason", sa.String(length=20), nullable=True))
    with op.batch_alter_table("simulations") as batch:
        batch.add_column(sa.Column("label", sa.String(length=200), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("simulations") as batch:
        batch.drop_column("label")
    with op.batch_alter_table("optimisations") as batch:
        batch.drop_column("stop_reason")
        batch.drop_column("notes")
