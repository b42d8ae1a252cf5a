# Image for the api, worker and migrate services of docker-compose.yml.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1
WORKDIR /app

# Dependencies first (cached while only the code changes).
COPY requirements-service.lock ./
RUN pip install -r requirements-service.lock
COPY pyproject.toml README.md* ./
COPY wheelchair ./wheelchair
COPY backend ./backend
COPY worker ./worker
RUN pip install --no-deps -e .

COPY . .
RUN useradd --create-home app && mkdir -p /app/data && chown app /app/data
USER app

EXPOSE 8000
CMD ["uvicorn", "backend.app.main:app", "--host", "0.0.0.0", "--port", "8000", "--http", "backend.app.core.server:TimedH11Protocol"]
