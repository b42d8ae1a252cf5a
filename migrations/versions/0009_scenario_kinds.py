"""Stored scenarios in the kinds' shape (issue 17): each holds its kind's fields only.

Until issue 17 a scenario was one flat object with every kind's fields (migration 0007 wrote them
all); now a scenario is its kind's class (wheelchair/scenarios.py) and is written with the fields
of its kind. This rewrites the scenarios of every study's spec and result and of every simulation's
request; the other kinds' fields, which the flat scenario ignored, are dropped. A spec without a
`model` (stored before the model variants) gets the one it ran, the paper's. Data only.

Revision ID: 0009
Revises: 0008
"""
from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

revision: str = "0009"
down_revision: str | None = "0008"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

COMMON = ("kind", "name", "duration", "user_mass_kg")
KIND_FIELDS = {  # each kind's own fields, as of issue 17
    "random": ("speed_kmh", "road_class", "phi0", "road_seed", "n_sines"),
    "step": ("step_time", "step_height"),
    "bump": ("pulse_time", "pulse_height"),
    "road_bump": ("speed_kmh", "bump_start", "bump_length", "bump_height"),
    "curb": ("speed_kmh", "curb_start", "curb_height"),
}
FLAT_FIELDS = {name for fields in KIND_FIELDS.values() for name in fields}

studies = sa.table("optimisations", sa.column("id", sa.String), sa.column("spec", sa.JSON),
                   sa.column("result", sa.JSON))
simulations = sa.table("simulations", sa.column("id", sa.String), sa.column("request", sa.JSON))


def scenario(stored: Any) -> Any:
    """A flat scenario without the other kinds' fields, its own in the order the kind's class writes them
    (anything else it holds, e.g. a front's run_time, stays after them)."""
    if not isinstance(stored, dict) or stored.get("kind", "random") not in KIND_FIELDS:
        return stored
    order = (*COMMON, *KIND_FIELDS[stored.get("kind", "random")])
    own = {name: stored[name] for name in order if name in stored}
    return own | {k: v for k, v in stored.items() if k not in order and k not in FLAT_FIELDS}


def with_scenarios(document: Any) -> Any:
    """A spec or a result with its `scenarios` list in the kinds' shape."""
    if not (isinstance(document, dict) and isinstance(document.get("scenarios"), list)):
        return document
    return document | {"scenarios": [scenario(s) for s in document["scenarios"]]}


def upgrade() -> None:
    connection = op.get_bind()
    for row in connection.execute(sa.select(studies)).mappings().all():
        values = {name: with_scenarios(row[name]) for name in ("spec", "result")}
        if isinstance(values["spec"], dict) and "model" not in values["spec"]:
            values["spec"] = {"model": "paper"} | values["spec"]
        changed = {name: value for name, value in values.items() if value != row[name]}
        if changed:
            connection.execute(studies.update().where(studies.c.id == row["id"]).values(**changed))
    for row in connection.execute(sa.select(simulations)).mappings().all():
        request = row["request"]
        if isinstance(request, dict) and scenario(request.get("scenario")) != request.get("scenario"):
            connection.execute(simulations.update().where(simulations.c.id == row["id"])
                               .values(request=request | {"scenario": scenario(request["scenario"])}))


def downgrade() -> None:
    """The flat shape reads the kinds' shape (a missing field takes its default): nothing to undo."""
