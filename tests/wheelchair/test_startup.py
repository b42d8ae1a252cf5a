"""A fast CLI start (issue 12 item 3): what `python -m wheelchair` imports, in a fresh interpreter.

A structural check, not a timed one (docs/performance.md "Start-up" and `make bench` have the times): `--help` builds
its parsers from the fields' declarations (`fields`, plain data) with the standard library only, and a
small study loads the kernel (numba) and the optimiser (pymoo) but none of sympy, scipy.signal,
scipy.stats, scipy.integrate, matplotlib or the benchmarks.
"""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# Runs `python -m wheelchair ARGS` as `-m` does, then writes the names of the loaded modules to a file.
PROBE = """
import json, runpy, sys
modules, args = sys.argv[1], json.loads(sys.argv[2])
sys.argv = ["wheelchair", *args]
try:
    runpy.run_module("wheelchair", run_name="__main__", alter_sys=True)
except SystemExit as stop:
    assert not stop.code, f"exit {stop.code}"
open(modules, "w").write(json.dumps(sorted(sys.modules)))
"""
STUDY = ["optimise", "--pop-size", "4", "--generations", "1", "--variables", "K_s", "--duration", "1", "--no-review"]
HEAVY_FOR_A_STUDY = ("sympy", "scipy.signal", "scipy.stats", "scipy.integrate", "scipy.optimize", "matplotlib",
                     "benchmarks", "wheelchair.jourdain", "wheelchair.plotting")


def loaded_modules(tmp_path, *args) -> set[str]:
    modules = tmp_path / "modules.json"
    done = subprocess.run([sys.executable, "-c", PROBE, str(modules), json.dumps(args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return set(json.loads(modules.read_text()))


def packages(modules: set[str], names) -> set[str]:
    """Those of `names` loaded, a package counting as loaded if any of its modules is."""
    return {name for name in names if any(m == name or m.startswith(name + ".") for m in modules)}


@pytest.mark.parametrize("argv", [["optimise", "--help"], ["simulate", "--help"], ["--help"]])
def test_help_loads_the_field_declarations_only(tmp_path, argv):
    """The help comes from `fields` (plain data): no request model, no pydantic, no numpy."""
    modules = loaded_modules(tmp_path, *argv)
    assert {"wheelchair.cli", "wheelchair.fields"} <= modules
    assert packages(modules, ("numpy", "pydantic", "pydantic_core", "sympy", "numba", "scipy", "matplotlib", "pymoo",
                              "wheelchair.commands", "wheelchair.request", "wheelchair.scenarios", "wheelchair.study",
                              "wheelchair.simulate", "wheelchair.presets", "wheelchair.batch",
                              "benchmarks")) == set()


def test_a_study_loads_the_kernel_and_the_optimiser_only(tmp_path):
    modules = loaded_modules(tmp_path, *STUDY)
    assert packages(modules, ("numba", "pymoo", "wheelchair.batch")) == {"numba", "pymoo", "wheelchair.batch"}
    assert packages(modules, HEAVY_FOR_A_STUDY) == set()
