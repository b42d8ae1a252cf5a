"""A search for chairs that the science accepts and then fails on: random one- and two-parameter overrides
of both models, each a simulation request (docs/reliability.md, "A chair that cannot stand still").

    .venv/bin/python scripts/override_search.py [--requests 2600] [--seconds 60]

Each request is refused with a field and a reason (the API's 422), or simulated on the rig step (0.5 s): the
run must end within --seconds with every figure of its summary finite. Values are drawn log-uniformly over
six decades about each parameter's default (either sign where it may be negative; zero now and then where it
may be zero), capped at the parameter's magnitude cap. Prints the count of each outcome and of each reason,
and every request that is neither refused nor simulated cleanly.
"""
from __future__ import annotations

import argparse
import collections
import multiprocessing
import re
import signal
import warnings

import numpy as np
from pydantic import ValidationError

from wheelchair.parameters import MAGNITUDE, MODEL_PARAMETERS, PARAMETER_INFO, PARAMETER_RULES, Parameters
from wheelchair.simulate import SimulationRequest

SCENARIO = {"kind": "step", "duration": 0.5}
DEFAULTS = Parameters()


def draw(seed: int, model: str) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    overrides = {}
    for name in rng.choice(MODEL_PARAMETERS[model], size=rng.integers(1, 3), replace=False):
        unit, rule = PARAMETER_INFO[name][0], PARAMETER_RULES[name]
        value = min((abs(getattr(DEFAULTS, name)) or 0.1) * 10 ** rng.uniform(-3, 3), MAGNITUDE[unit])
        if rule == "finite" and rng.random() < 0.5:
            value = -value
        if rule == "nonnegative" and rng.random() < 0.1:
            value = 0.0
        overrides[str(name)] = float(value)
    return overrides


def non_finite(value, path: str = ""):
    """The paths of the summary's figures that are NaN or infinite."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from non_finite(item, f"{path}.{key}")
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from non_finite(item, path)
    elif isinstance(value, float) and not np.isfinite(value):
        yield path


class TooSlow(Exception):
    pass


def _too_slow(*_):
    raise TooSlow


def judge(job: tuple[int, str, float]) -> tuple[str, str, dict]:
    """(outcome, detail, overrides) of one request: refused, simulated, or one of the defects."""
    seed, model, seconds = job
    warnings.simplefilter("ignore")
    overrides = draw(seed, model)
    try:
        request = SimulationRequest(model=model, overrides=overrides, scenario=SCENARIO)
    except ValidationError as err:
        error = err.errors()[0]
        reason = re.sub(r"-?\d[\d.]*(e[-+]?\d+)?", "#", error["msg"])[:100]  # numbers out: one line per reason
        return "refused", f"{'.'.join(map(str, error['loc']))}: {reason}", overrides
    except Exception as err:  # noqa: BLE001 - a defect to report, whatever it is
        return "DEFECT: validation raised", f"{type(err).__name__}: {err}"[:200], overrides
    signal.signal(signal.SIGALRM, _too_slow)
    signal.alarm(int(seconds))
    try:
        bad = sorted(non_finite(request.run().summary()))
        return ("DEFECT: not finite", ", ".join(bad), overrides) if bad else ("simulated", "", overrides)
    except TooSlow:
        return f"DEFECT: slower than {seconds:g} s", "", overrides
    except Exception as err:  # noqa: BLE001
        return "DEFECT: failed in simulation", f"{type(err).__name__}: {err}"[:200], overrides
    finally:
        signal.alarm(0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--requests", type=int, default=2600, help="requests in all, half per model")
    parser.add_argument("--seconds", type=float, default=60.0, help="a simulation's time limit")
    args = parser.parse_args()
    jobs = [(seed, model, args.seconds) for model in ("paper", "pitch") for seed in range(args.requests // 2)]
    with multiprocessing.Pool(2) as pool:
        results = pool.map(judge, jobs, chunksize=8)
    outcomes = collections.Counter((model, outcome) for (_, model, _), (outcome, _, _) in zip(jobs, results))
    for (model, outcome), count in sorted(outcomes.items()):
        print(f"{model:6} {outcome:32} {count}")
    print()
    for (outcome, detail), count in collections.Counter((o, d) for o, d, _ in results if o != "simulated").most_common():
        print(f"{count:5}  {outcome}: {detail}")
    print()
    for (_, model, _), (outcome, detail, overrides) in zip(jobs, results):
        if outcome.startswith("DEFECT"):
            print(model, outcome, detail, overrides)


if __name__ == "__main__":
    main()
