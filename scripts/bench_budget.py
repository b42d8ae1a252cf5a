"""Peak memory and time of the largest requests the service accepts (issue 22; docs/reliability.md).

Each case runs in a fresh Python process, as a worker's pool process would run it, and reports its wall time
and peak RSS (ru_maxrss). The cases sit at the default limits (backend/app/core/config.py):

- simulation: a random road of MAX_SINES = 2000 sines over the distance that makes MAX_ROAD_TERMS (25 m at
  8 km/h), the accurate simulator (the worker's SimulationRequest.run);
- study: MAX_SCENARIOS (12) such roads and MAX_POP_SIZE = 1000 designs, one generation (a study's memory is its
  road tables and its population; more generations repeat the same work);
- the same study's road tables alone, built in slices (today) and in one product per table (before issue 22).

    python scripts/bench_budget.py            # every case
    python scripts/bench_budget.py simulation # one
"""

import json
import resource
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from backend.app.api.convert import road_terms  # noqa: E402
from backend.app.core.config import Settings  # noqa: E402
from wheelchair.scenarios import Scenario  # noqa: E402

LIMITS = Settings(_env_file=None)
SPEED_KMH = 8.0
# the longest run whose road (MAX_SINES sines) stays within MAX_ROAD_TERMS
DURATION = LIMITS.MAX_ROAD_TERMS / LIMITS.MAX_SINES * 5e-4 / (SPEED_KMH / 3.6)
ROAD = {"kind": "random", "n_sines": LIMITS.MAX_SINES, "duration": round(DURATION, 2), "speed_kmh": SPEED_KMH}
ROADS = [ROAD | {"road_seed": seed} for seed in range(LIMITS.MAX_SCENARIOS)]


# each case imports what it runs inside its function, so that a fresh process holds no other case's modules


def simulation() -> dict:
    from wheelchair.simulate import SimulationRequest
    result = SimulationRequest.model_validate({"scenario": ROAD}).run()
    return {"nfev": result.stats["nfev"]}


def study() -> dict:
    from wheelchair.study import StudySpec, run_study
    spec = StudySpec.model_validate({"scenarios": ROADS, "pop_size": LIMITS.MAX_POP_SIZE, "n_gen": 1})
    return {"front": len(run_study(spec).run.F)}


def tables(sliced: bool = True) -> dict:
    import wheelchair.road
    from wheelchair.batch import InputTable
    if not sliced:
        wheelchair.road.ROAD_CHUNK_TERMS = 1 << 62  # every table as one product, as before issue 22
    built = [InputTable.build(Scenario.model_validate(road).excitation(), Scenario.model_validate(road).run_time)
             for road in ROADS]
    return {"points": sum(len(t.front) for t in built)}


CASES = {"simulation": simulation, "study": study, "tables": tables, "tables-unsliced": lambda: tables(False)}


def measure(name: str) -> dict:
    """Run one case in a fresh interpreter: its wall time and peak RSS."""
    out = subprocess.run([sys.executable, __file__, "--child", name], capture_output=True, text=True, check=True, cwd=REPO)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str]) -> None:
    if argv[:1] == ["--child"]:
        started = time.perf_counter()
        extra = CASES[argv[1]]()
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
        print(json.dumps({"case": argv[1], "seconds": round(time.perf_counter() - started, 1), "peak_rss_mib": round(rss)} | extra))
        return
    print(f"largest accepted road: {ROAD} ({road_terms(Scenario.model_validate(ROAD)):,} terms, "
          f"MAX_ROAD_TERMS={LIMITS.MAX_ROAD_TERMS:,})", flush=True)
    for name in argv or list(CASES):
        print(json.dumps(measure(name)), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
