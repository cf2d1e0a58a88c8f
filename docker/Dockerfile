# evonav's service in a container: `evonav serve` on port 8000, its data (the SQLite database) on the /data volume.
#   docker build -f docker/Dockerfile -t evonav .          (from the repository's root)
#   docker run -p 127.0.0.1:8000:8000 -v evonav-data:/data evonav
# EXTRAS picks the optional extras: `postgres` by default; `postgres,ray` for the Ray executor (compose.yaml).
# PIP_CERT: a CA bundle inside the base image for pip, where the network re-signs TLS (docker/test.sh sets it).
# `make docker-test` builds this image and checks it (docker/test.sh); what it checked: docs/deploy.md.

ARG PYTHON_IMAGE=python:3.11-slim-bookworm

# -- build: a wheel of evonav (code, dashboard, migrations), installed into a virtual environment ---------------
FROM ${PYTHON_IMAGE} AS build
ARG EXTRAS=postgres
ARG PIP_CERT=
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /src
# A C compiler for the native episode engine (sim/native, built into the wheel by setup.py), and Python's headers
# where the base lacks them (a Debian-made base; the python:* images have their own). Only this stage has them.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends gcc libc6-dev \
    && { [ -f "$(python -c 'import sysconfig; print(sysconfig.get_paths()["include"])')/Python.h" ] \
         || apt-get install -y --no-install-recommends python3-dev; } \
    && rm -rf /var/lib/apt/lists/*
COPY pyproject.toml setup.py MANIFEST.in README.md LICENSE ./
COPY sim ./sim
COPY learners ./learners
COPY server ./server
COPY web ./web
COPY migrations ./migrations
# The wheel carries web/ and migrations/ as package data (pyproject.toml), so the image holds no source tree:
# what runs is what `pip install evonav` installs.
RUN python -m venv /app/.venv \
    && /app/.venv/bin/python -m pip wheel --no-cache-dir ${PIP_CERT:+--cert "$PIP_CERT"} --no-deps --wheel-dir /wheels . \
    && set -- /wheels/evonav-*.whl \
    && /app/.venv/bin/python -m pip install --no-cache-dir ${PIP_CERT:+--cert "$PIP_CERT"} "$1[${EXTRAS}]" \
    && find /app -name '__pycache__' -prune -exec rm -rf {} +

# -- run: the virtual environment alone, as a user without privileges ------------------------------------------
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
