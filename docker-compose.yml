# The service on PostgreSQL and Redis:
#   docker compose up --build                 # API on http://127.0.0.1:8000/docs
#   docker compose up --build --scale worker=4
#   EVALUATION_CHUNKS=8 docker compose up --build --scale evaluator=8   # one study over 8 evaluators
# `migrate` runs `alembic upgrade head` once; api and worker start after it succeeded.
name: wheelchair

x-app: &app
  build: .
  image: wheelchair-suspension:latest
  environment: &app-env
    DATABASE_URL: postgresql+psycopg://wheelchair:wheelchair@postgres:5432/wheelchair
    REDIS_URL: redis://redis:6379/0
    AUTO_MIGRATE: "false"
    # API_KEYS=alice:secret docker compose up  (empty = open local mode; see docs/reliability.md)
    API_KEYS: ${API_KEYS:-}
    CORS_ORIGINS: ${CORS_ORIGINS:-}
  restart: unless-stopped

services:
  postgres:
    image: postgres:16-alpine
    environment:
      POSTGRES_USER: wheelchair
      POSTGRES_PASSWORD: wheelchair
      POSTGRES_DB: wheelchair
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U wheelchair -d wheelchair"]
      interval: 5s
      timeout: 5s
      retries: 10
    restart: unless-stopped

  redis:
    image: redis:7-alpine
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redisdata:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  migrate:
    <<: *app
    command: ["alembic", "-c", "alembic.ini", "upgrade", "head"]
    restart: "no"
    depends_on:
      postgres:
        condition: service_healthy

  api:
    <<: *app
    environment:
      <<: *app-env
      # large blocks (time-history reads) go straight back to the system: see API_ENV in scripts/run.py
      MALLOC_MMAP_THRESHOLD_: "131072"
    # Slow clients are cut off (backend/app/core/server.py): a request must arrive within
    # REQUEST_READ_TIMEOUT s (default 10), an idle keep-alive connection lasts 5 s.
    command: ["uvicorn", "backend.app.main:app", "--host", "0.0.0.0", "--port", "8000",
              "--http", "backend.app.core.server:TimedH11Protocol", "--timeout-keep-alive", "5"]
    ports:
      - "127.0.0.1:8000:8000"
    depends_on:
      migrate:
        condition: service_completed_successfully
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/v1/health/', timeout=5)"]
      interval: 10s
      timeout: 10s
      retries: 5
      start_period: 20s

  worker:
    <<: *app
    # Studies, one at a time per container; scale out with --scale worker=N.
    command: ["celery", "-A", "worker.celery_app", "worker", "-Q", "optimisations", "-n", "optimisations@%h",
              "--concurrency", "1", "--loglevel", "INFO"]
    environment:
      <<: *app-env
      # each generation in this many chunks for the evaluators (0: evaluated here); at least --scale evaluator=N
      EVALUATION_CHUNKS: ${EVALUATION_CHUNKS:-4}
    depends_on: &worker_depends
      migrate:
        condition: service_completed_successfully
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD-SHELL", "celery -A worker.celery_app inspect ping -d optimisations@$$HOSTNAME --timeout 10"]
      interval: 30s
      timeout: 20s
      retries: 3
      start_period: 30s
    # A study in progress is checkpointed every CHECKPOINT_INTERVAL s; a stopped worker's task is
    # redelivered (Redis visibility timeout, see BROKER_VISIBILITY_TIMEOUT) and resumes.
    stop_grace_period: 30s

  evaluator:
    <<: *app
    # A study's evaluations, one chunk at a time per container and one thread each (issue 21):
    # scale out with --scale evaluator=N, with EVALUATION_CHUNKS >= N. Evaluators take nothing else,
    # so a study never waits behind work queued after it.
    command: ["celery", "-A", "worker.celery_app", "worker", "-Q", "evaluations", "-n", "evaluations@%h",
              "--concurrency", "1", "--loglevel", "INFO"]
    environment:
      <<: *app-env
      NUMBA_NUM_THREADS: "1"
    depends_on: *worker_depends
    healthcheck:
      test: ["CMD-SHELL", "celery -A worker.celery_app inspect ping -d evaluations@$$HOSTNAME --timeout 10"]
      interval: 30s
      timeout: 20s
      retries: 3
      start_period: 30s
    stop_grace_period: 30s

  worker-simulations:
    <<: *app
    # Simulations have their own worker, so that one never waits behind a study.
    command: ["celery", "-A", "worker.celery_app", "worker", "-Q", "simulations", "-n", "simulations@%h",
              "--concurrency", "1", "--loglevel", "INFO"]
    depends_on: *worker_depends
    healthcheck:
      test: ["CMD-SHELL", "celery -A worker.celery_app inspect ping -d simulations@$$HOSTNAME --timeout 10"]
      interval: 30s
      timeout: 20s
      retries: 3
      start_period: 30s
    stop_grace_period: 30s

volumes:
  pgdata:
  redisdata:
