"""Stored random roads name their band (issue 19): `band_hz` null, the paper's Tab. 6 spacing they ran on.

A random road may now give its band in Hz at its speed (wheelchair/scenarios.py, `band_hz`); one
without it is the road it always was, and is written with `band_hz: null` last among its fields.
This writes that into the random roads of every study's spec and result and of every simulation's
request, so that a stored scenario reads back as the current code writes it. (A scenario's
`overrides`, added at the same time, is written only when it has some: nothing stored has any.)
Data only.

Revision ID: 0010
Revises: 0009
"""
from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

revision: str = "0010"
down_revision: str | None = "0009"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

RANDOM_FIELDS = ("kind", "name", "duration", "user_mass_kg", "speed_kmh", "road_class", "phi0", "road_seed", "n_sines")

studies = sa.table("optimisations", sa.column("id", sa.String), sa.column("spec", sa.JSON),
                   sa.column("result", sa.JSON))
simulations = sa.table("simulations", sa.column("id", sa.String), sa.column("request", sa.JSON))


def scenario(stored: Any) -> Any:
    """A random road with `band_hz` after its own fields (anything else it holds, e.g. a front's run_time, after it)."""
    if not isinstance(stored, dict) or stored.get("kind", "random") != "random" or "band_hz" in stored:
        return stored
    own = {name: stored[name] for name in RANDOM_FIELDS if name in stored}
    return own | {"band_hz": None} | {k: v for k, v in stored.items() if k not in own}


def with_scenarios(document: Any) -> Any:
    if not (isinstance(document, dict) and isinstance(document.get("scenarios"), list)):
        return document
    return document | {"scenarios": [scenario(s) for s in document["scenarios"]]}


def upgrade() -> None:
    connection = op.get_bind()
    for row in connection.execute(sa.select(studies)).mappings().all():
        changed = {name: with_scenarios(row[name]) for name in ("spec", "result")}
        changed = {name: value for name, value in changed.items() if value != row[name]}
        if changed:
            connection.execute(studies.update().where(studies.c.id == row["id"]).values(**changed))
    for row in connection.execute(sa.select(simulations)).mappings().all():
        request = row["request"]
        if isinstance(request, dict) and scenario(request.get("scenario")) != request.get("scenario"):
            connection.execute(simulations.update().where(simulations.c.id == row["id"])
                               .values(request=request | {"scenario": scenario(request["scenario"])}))


def downgrade() -> None:
    """A road without band_hz reads as one with it null: nothing to undo."""
