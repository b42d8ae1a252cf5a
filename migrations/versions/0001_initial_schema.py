"""initial schema

Revision ID: 0001
Revises: 
Create Date: 2026-12-13
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op


revision: str = '0001'
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    """Upgrade to this revision."""
    op.create_table('optimisations',
    sa.Column('id', sa.String(length=32), nullable=False),
    sa.Column('name', sa.String(length=200), nullable=True),
    sa.Column('spec', sa.JSON(), nullable=False),
    sa.Column('status', sa.String(length=16), nullable=False),
    sa.Column('error', sa.Text(), nullable=True),
    sa.Column('cancel_requested', sa.Boolean(), nullable=False),
    sa.Column('task_id', sa.String(length=64), nullable=True),
    sa.Column('attempts', sa.Integer(), nullable=False),
    sa.Column('n_gen', sa.Integer(), nullable=False),
    sa.Column('generation', sa.Integer(), nullable=False),
    sa.Column('n_eval', sa.Integer(), nullable=False),
    sa.Column('elapsed', sa.Float(), nullable=True),
    sa.Column('eta', sa.Float(), nullable=True),
    sa.Column('hypervolume', sa.Float(), nullable=True),
    sa.Column('checkpoint', sa.LargeBinary(), nullable=True),
    sa.Column('checkpoint_generation', sa.Integer(), nullable=True),
    sa.Column('live_front', sa.JSON(), nullable=True),
    sa.Column('result', sa.JSON(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('started_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('finished_at', sa.DateTime(timezone=True), nullable=True),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_optimisations'))
    )
    with op.batch_alter_table('optimisations', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_optimisations_created_at'), ['created_at'], unique=False)
        batch_op.create_index(batch_op.f('ix_optimisations_status'), ['status'], unique=False)

    op.create_table('simulations',
    sa.Column('id', sa.String(length=32), nullable=False),
    sa.Column('request', sa.JSON(), nullable=False),
    sa.Column('status', sa.String(length=16), nullable=False),
    sa.Column('error', sa.Text(), nullable=True),
    sa.Column('task_id', sa.String(length=64), nullable=True),
    sa.Column('summary', sa.JSON(), nullable=True),
    sa.Column('histories', sa.JSON(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('started_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('finished_at', sa.DateTime(timezone=True), nullable=True),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_simulations'))
    )
    with op.batch_alter_table('simulations', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_simulations_created_at'), ['created_at'], unique=False)
        batch_op.create_index(batch_op.f('ix_simulations_status'), ['status'], unique=False)

    op.create_table('optimisation_progress',
    sa.Column('id', sa.Integer(), autoincrement=True, nullable=False),
    sa.Column('optimisation_id', sa.String(length=32), nullable=False),
    sa.Column('generation', sa.Integer(), nullable=False),
    sa.Column('n_gen', sa.Integer(), nullable=False),
    sa.Column('n_eval', sa.Integer(), nullable=False),
    sa.Column('elapsed', sa.Float(), nullable=False),
    sa.Column('eta', sa.Float(), nullable=True),
    sa.Column('hypervolume', sa.Float(), nullable=True),
    sa.Column('n_front', sa.Integer(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['optimisation_id'], ['optimisations.id'], name=op.f('fk_optimisation_progress_optimisation_id_optimisations'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_optimisation_progress')),
    sa.UniqueConstraint('optimisation_id', 'generation', name=op.f('uq_optimisation_progress_optimisation_id_generation'))
    )
    with op.batch_alter_table('optimisation_progress', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_optimisation_progress_optimisation_id'), ['optimisation_id'], unique=False)

    op.create_table('pareto_solutions',
    sa.Column('id', sa.Integer(), autoincrement=True, nullable=False),
    sa.Column('optimisation_id', sa.String(length=32), nullable=False),
    sa.Column('position', sa.Integer(), nullable=False),
    sa.Column('x', sa.JSON(), nullable=False),
    sa.Column('f', sa.JSON(), nullable=False),
    sa.ForeignKeyConstraint(['optimisation_id'], ['optimisations.id'], name=op.f('fk_pareto_solutions_optimisation_id_optimisations'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_pareto_solutions')),
    sa.UniqueConstraint('optimisation_id', 'position', name=op.f('uq_pareto_solutions_optimisation_id_position'))
    )
    with op.batch_alter_table('pareto_solutions', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_pareto_solutions_optimisation_id'), ['optimisation_id'], unique=False)



def downgrade() -> None:
    """Downgrade to the previous revision."""
    with op.batch_alter_table('pareto_solutions', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_pareto_solutions_optimisation_id'))

    op.drop_table('pareto_solutions')
    with op.batch_alter_table('optimisation_progress', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_optimisation_progress_optimisation_id'))

    op.drop_table('optimisation_progress')
    with op.batch_alter_table('simulations', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_simulations_status'))
        batch_op.drop_index(batch_op.f('ix_simulations_created_at'))

    op.drop_table('simulations')
    with op.batch_alter_table('optimisations', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_optimisations_status'))
        batch_op.drop_index(batch_op.f('ix_optimisations_created_at'))

    op.drop_table('optimisations')
