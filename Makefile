# Two commands on a fresh machine with Python 3.11+: `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

LOCK_PYTHON := 3.11

.PHONY: lock install schema lint test test-fast bench bench-service load run clean

# Every dependency comes from requirements.lock (exact versions), so a fresh clone installs what CI tested.
$(STAMP): pyproject.toml requirements.lock
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q -r requirements.lock
	$(BIN)/pip install -q --no-deps -e .
	touch $(STAMP)

lock: install  ## refresh both lock files from pyproject.toml (after changing a dependency)
	$(BIN)/pip install -q uv
	$(BIN)/uv pip compile -q --upgrade pyproject.toml --extra dev --python-version $(LOCK_PYTHON) -o requirements.lock
	$(BIN)/uv pip compile -q pyproject.toml --extra service --python-version $(LOCK_PYTHON) -c requirements.lock -o requirements-service.lock

install: $(STAMP)  ## create .venv and install the project with its test tools

schema: install  ## rewrite wheelchair/scenario_schema.json (the CLI's scenario flags) after changing a scenario kind
	$(BIN)/python -m wheelchair.scenarios

lint: install  ## ruff and mypy (wheelchair/, backend/), configured in pyproject.toml
	$(BIN)/ruff check .
	$(BIN)/mypy

test: install  ## the whole test suite (needs Redis and PostgreSQL on 127.0.0.1; see README.md)
	$(BIN)/python -m pytest

test-fast: install  ## the science package only
	$(BIN)/python -m pytest tests/wheelchair

bench: install  ## speed and accuracy figures of the science package (docs/performance.md)
	$(BIN)/python -m benchmarks

bench-service: install  ## submission latency and service overhead (docs/performance.md)
	$(BIN)/python scripts/bench_service.py --spawn

load: install  ## 50 clients for 60 s against its own API + 2 workers (docs/reliability.md)
	$(BIN)/python scripts/load_test.py --spawn --workers 2

run: install  ## API + one worker on http://127.0.0.1:8000 (SQLite and an embedded broker by default); EVALUATORS=N adds N evaluation workers
	$(BIN)/python scripts/run.py --evaluators $(or $(EVALUATORS),0)

clean:
	rm -rf $(VENV) data *.egg-info .pytest_cache .mypy_cache .ruff_cache
