# evonav with Docker Compose (run from the repository's root or from docker/):
#
#   docker compose -f docker/compose.yaml up -d
#       the service alone: SQLite on the evonav-data volume, on http://127.0.0.1:8000
#
#   POSTGRES_PASSWORD=... RAY_AUTH_TOKEN=... docker compose -f docker/compose.yaml --profile scale up -d --scale ray-worker=3
#       the scaled setup: PostgreSQL, a Ray head, Ray workers, and the service (evonav-scale, also on port 8000,
#       so stop the default one first) training every run as a Ray task on the workers
#
# Variables are read for the whole file whichever profile runs, so the scaled setup's have empty defaults: its
# containers refuse to start without them. Ray token authentication is on in the scaled setup: every Ray process (head, workers, and the service, which
# joins the cluster as a node without CPUs) needs the same RAY_AUTH_TOKEN. See docs/deploy.md.

name: evonav

x-evonav-ray-image: &ray-image
  image: evonav:ray
  build:
    context: ..
    dockerfile: docker/Dockerfile
    args:
      EXTRAS: postgres,ray

x-ray-environment: &ray-environment
  RAY_AUTH_MODE: token
  RAY_AUTH_TOKEN: ${RAY_AUTH_TOKEN:-}  # without one, Ray refuses to start and says so
  RAY_USAGE_STATS_ENABLED: "0"

services:
  evonav:
    image: evonav:latest
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8000:8000"
    volumes:
      - evonav-data:/data
    environment:
      EVONAV_WORKERS: ${EVONAV_WORKERS:-2}
      EVONAV_API_TOKEN: ${EVONAV_API_TOKEN:-}
    restart: unless-stopped

  postgres:
    profiles: [scale]
    image: postgres:16-bookworm
    environment:
      POSTGRES_USER: evonav
      POSTGRES_DB: evonav
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-}  # without one, the postgres image refuses to start and says so
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "evonav", "-d", "evonav"]
      interval: 5s
      timeout: 3s
      retries: 20
    restart: unless-stopped

  ray-head:
    profiles: [scale]
    <<: *ray-image
    command: ["ray", "start", "--head", "--port=6379", "--num-cpus=0", "--include-dashboard=false", "--block"]
    environment: *ray-environment
    shm_size: 2gb
    restart: unless-stopped

  ray-worker:
    profiles: [scale]
    <<: *ray-image
    command: ["ray", "start", "--address=ray-head:6379", "--block"]
    environment: *ray-environment
    shm_size: 2gb
    depends_on: [ray-head]
    restart: unless-stopped

  evonav-scale:
    profiles: [scale]
    <<: *ray-image
    # The service joins the cluster as a node without CPUs (so no run trains beside the API), then drives it.
    command: ["sh", "-c", "ray start --address=ray-head:6379 --num-cpus=0 && exec evonav serve"]
    ports:
      - "127.0.0.1:8000:8000"
    environment:
      <<: *ray-environment
      EVONAV_DATABASE_URL: postgresql+psycopg://evonav:${POSTGRES_PASSWORD:-}@postgres:5432/evonav
      EVONAV_EXECUTOR: ray
      EVONAV_RAY_ADDRESS: auto
      EVONAV_WORKERS: ${EVONAV_WORKERS:-8}
      EVONAV_API_TOKEN: ${EVONAV_API_TOKEN:-}
    shm_size: 2gb
    depends_on:
      postgres:
        condition: service_healthy
      ray-head:
        condition: service_started
    restart: unless-stopped

volumes:
  evonav-data:
  postgres-data:
