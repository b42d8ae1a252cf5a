"""The genetic algorithm's settings, declared once: a study's (StudySpec inherits them), the optimiser's
(`optimise.optimise` takes them) and its checkpoint's (stored as they are, `model_dump`).

Defaults, bounds and descriptions are fields.STUDY's (the command line's help reads them too). GA
settings left None take pymoo's defaults (optimise.py relates them to the paper's gamultiobj settings).
This module needs pydantic, not pymoo: a study's declaration loads without the optimiser (start-up time).
"""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from .fields import STUDY, TERMINATIONS
from .request import Request

Termination = Literal[TERMINATIONS]  # type: ignore[valid-type]
GA_FIELDS = ("pop_size", "n_gen", "seed", "crossover_prob", "crossover_eta", "mutation_prob", "mutation_eta",
             "termination", "ftol")


class GASettings(Request):
    """Population, generations, seed, the SBX and PM operators' settings and the termination."""

    pop_size: int = Field(**STUDY["pop_size"])
    n_gen: int = Field(**STUDY["n_gen"])
    seed: int = Field(**STUDY["seed"])
    crossover_prob: float | None = Field(**STUDY["crossover_prob"])
    crossover_eta: float | None = Field(**STUDY["crossover_eta"])
    mutation_prob: float | None = Field(**STUDY["mutation_prob"])
    mutation_eta: float | None = Field(**STUDY["mutation_eta"])
    termination: Termination = Field(**STUDY["termination"])
    ftol: float = Field(**STUDY["ftol"])

    def ga_settings(self) -> GASettings:
        """These settings alone (of a StudySpec, say), as the optimiser and its checkpoint take them."""
        return GASettings.model_validate({name: getattr(self, name) for name in GA_FIELDS})
