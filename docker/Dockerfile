# evonav's service in a container: `evonav serve` on port 8000, its data (the SQLite database) on the /data volume.
#   docker build -f docker/Dockerfile -t evonav .          (from the repository's root)
#   docker run -p 127.0.0.1:8000:8000 -v evonav-data:/data evonav
# EXTRAS picks the optional extras: `postgres` by default; `postgres,ray` for the Ray executor (compose.yaml).
# What was and was not run without a Docker engine: docs/deploy.md.

ARG PYTHON_IMAGE=python:3.11-slim-bookworm

# -- build: the virtual environment, installed as `make run` installs it (pip install -e .) -----------------------
FROM ${PYTHON_IMAGE} AS build
ARG EXTRAS=postgres
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /app
COPY pyproject.toml README.md alembic.ini ./
COPY sim ./sim
COPY learners ./learners
COPY server ./server
COPY migrations ./migrations
# Editable, like the Makefile: the migrations are found next to the code (server/db/migrate.py), not in a wheel.
RUN python -m venv /app/.venv \
    && /app/.venv/bin/python -m pip install --no-cache-dir -e ".[${EXTRAS}]" \
    && find /app -name '__pycache__' -prune -exec rm -rf {} +

# -- run: the same files without the build's leftovers, as a user without privileges ---------------------------
FROM ${PYTHON_IMAGE} AS run
RUN groupadd --system --gid 10001 evonav \
    && useradd --system --uid 10001 --gid evonav --home-dir /home/evonav --create-home evonav \
    && mkdir -p /data && chown evonav:evonav /data
COPY --from=build --chown=root:root /app /app
ENV PATH=/app/.venv/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    EVONAV_DATA_DIR=/data \
    EVONAV_HOST=0.0.0.0 \
    EVONAV_PORT=8000 \
    RAY_USAGE_STATS_ENABLED=0
WORKDIR /data
USER 10001:10001
VOLUME ["/data"]
EXPOSE 8000
# /api/health answers 503 when the supervisor has stopped: urlopen raises, the check fails.
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD ["python", "-c", "import os, urllib.request; urllib.request.urlopen(f\"http://127.0.0.1:{os.environ['EVONAV_PORT']}/api/health\", timeout=4)"]
CMD ["evonav", "serve"]
