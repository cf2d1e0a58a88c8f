#!/usr/bin/env bash
# `make docker-test`: build the image from docker/Dockerfile and check that it starts and works, on a machine
# without Docker Hub. Run by hand (not by CI): it needs root, a Docker engine, and a few minutes.
#
# What it does:
#  1. a Docker engine: Debian's docker.io (`apt-get install docker.io debootstrap`); dockerd is started if none
#     answers, and stopped again at the end if this script started it;
#  2. a Python base image made from Debian's own packages, when there is none yet: debootstrap a minimal
#     bookworm with python3, python3-venv, python-is-python3, ca-certificates and passwd (the Dockerfile adds a
#     user), this machine's CA bundle copied in (the registries are reached through it), imported as
#     local/python:3.11-bookworm;
#  3. the image: docker build --network host, on that base, passing the CA bundle's path to pip;
#  4. the container, on the host's network with a port of its own, and checks: it runs as a user without
#     privileges; /api/health answers ok; /, /web/app.js, /live/, /viser/ and /vendor/plotly.min.js are served;
#     an experiment (2 learners x 1 run) trains to the end and its network downloads; Docker's own health check
#     reports healthy; the database is on the /data volume.
# Environment: EVONAV_DOCKER_PORT (default 18000), EVONAV_DOCKER_BASE (default local/python:3.11-bookworm),
# EVONAV_DOCKER_KEEP=1 keeps the container and its volume afterwards. The base image and evonav:docker-test stay, so
# a second run reuses their layers.
set -euo pipefail
cd "$(dirname "$0")/.."

PORT="${EVONAV_DOCKER_PORT:-18000}"
BASE="${EVONAV_DOCKER_BASE:-local/python:3.11-bookworm}"
IMAGE="evonav:docker-test"
NAME="evonav-docker-test-$$"
VOLUME="evonav-docker-test-$$"
CA=/etc/ssl/certs/ca-certificates.crt
WORK="$(mktemp -d /tmp/evonav-docker-test.XXXXXX)"
STARTED_DOCKERD=""

say() { printf '== %s\n' "$*"; }
fail() {
	printf 'docker-test: FAILED: %s\n' "$*" >&2
	if docker inspect "$NAME" >/dev/null 2>&1; then
		echo "-- the container's log:" >&2
		docker logs "$NAME" 2>&1 | tail -n 40 >&2
	fi
	exit 1
}

cleanup() {
	if [ "${EVONAV_DOCKER_KEEP:-0}" != 1 ]; then
		docker rm -f "$NAME" >/dev/null 2>&1 || true
		docker volume rm "$VOLUME" >/dev/null 2>&1 || true
	fi
	if [ -n "$STARTED_DOCKERD" ]; then
		kill "$STARTED_DOCKERD" 2>/dev/null || true
		wait "$STARTED_DOCKERD" 2>/dev/null || true
	fi
	rm -rf "$WORK"
}
trap cleanup EXIT

for tool in docker dockerd debootstrap curl python3; do
	command -v "$tool" >/dev/null || fail "$tool is missing: apt-get install docker.io debootstrap curl"
done
[ "$(id -u)" = 0 ] || fail "run it as root (debootstrap and dockerd need it)"

# -- 1. an engine ---------------------------------------------------------------------------------------------
if ! docker info >/dev/null 2>&1; then
	say "starting dockerd (log: $WORK/dockerd.log)"
	dockerd >"$WORK/dockerd.log" 2>&1 &
	STARTED_DOCKERD=$!
	for _ in $(seq 60); do
		docker info >/dev/null 2>&1 && break
		sleep 1
	done
	docker info >/dev/null 2>&1 || { tail -n 20 "$WORK/dockerd.log" >&2; fail "dockerd did not start"; }
fi

# -- 2. a base image from Debian's packages ---------------------------------------------------------------------
if ! docker image inspect "$BASE" >/dev/null 2>&1; then
	say "debootstrap a minimal bookworm with Python 3.11 for $BASE"
	debootstrap --variant=minbase --include=python3,python3-venv,python-is-python3,ca-certificates,passwd \
		bookworm "$WORK/root" >"$WORK/debootstrap.log" 2>&1 || { tail -n 20 "$WORK/debootstrap.log" >&2; fail "debootstrap"; }
	cp "$CA" "$WORK/root$CA"
	tar -C "$WORK/root" -c . | docker import - "$BASE" >/dev/null
	rm -rf "$WORK/root"
fi

# -- 3. the image ----------------------------------------------------------------------------------------------
say "docker build (on $BASE)"
docker build --network host --build-arg PYTHON_IMAGE="$BASE" --build-arg PIP_CERT="$CA" \
	-f docker/Dockerfile -t "$IMAGE" . >"$WORK/build.log" 2>&1 || { tail -n 30 "$WORK/build.log" >&2; fail "docker build"; }
docker image inspect "$IMAGE" --format 'image: {{.Id}} ({{.Size}} bytes)'

# -- 4. the container ------------------------------------------------------------------------------------------
say "docker run on port $PORT"
docker volume create "$VOLUME" >/dev/null
docker run -d --name "$NAME" --network host -e EVONAV_PORT="$PORT" -e EVONAV_WORKERS=2 \
	-v "$VOLUME":/data "$IMAGE" >/dev/null
URL="http://127.0.0.1:$PORT"
for _ in $(seq 120); do
	curl -fsS "$URL/api/health" >/dev/null 2>&1 && break
	[ "$(docker inspect -f '{{.State.Running}}' "$NAME")" = true ] || fail "the container exited"
	sleep 1
done
curl -fsS "$URL/api/health" >"$WORK/health.json" || fail "/api/health does not answer"
python3 - "$WORK/health.json" <<'EOF' || fail "/api/health is not ok"
import json, sys
health = json.load(open(sys.argv[1]))
assert health["status"] == "ok" and health["supervisor"] and health["database"] == "ok", health
print("health:", health)
EOF

[ "$(docker exec "$NAME" id -u)" != 0 ] || fail "the service runs as root"
echo "user: $(docker exec "$NAME" id)"
[ -z "$(docker exec "$NAME" sh -c 'ls /app 2>/dev/null | grep -v "^\.venv$"')" ] || fail "source files in /app: the image should hold the installed wheel only"

for path in / /web/app.js /web/css/style.css /live/ /live/live.js /viser/ /vendor/plotly.min.js /docs; do
	code=$(curl -s -o "$WORK/page" -w '%{http_code}' "$URL$path")
	[ "$code" = 200 ] || fail "GET $path answered $code"
	echo "GET $path: 200, $(wc -c <"$WORK/page") bytes"
done
curl -fsS "$URL/" | grep -q '/web/app.js' || fail "/ is not the dashboard"

say "an experiment, trained to the end"
curl -fsS -X POST "$URL/api/experiments" -H 'content-type: application/json' -d '{
  "name": "docker-test", "scenario": {"preset": "dense"},
  "learners": [{"kind": "rule-based"}, {"kind": "neuroevolution"}], "episodes": 60, "runs": 1, "seed": 0}' \
	>"$WORK/created.json" || fail "POST /api/experiments"
ID=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["id"])' "$WORK/created.json")
STATUS=""
for _ in $(seq 300); do
	STATUS=$(curl -fsS "$URL/api/experiments/$ID" | python3 -c 'import json, sys; print(json.load(sys.stdin)["status"])')
	case "$STATUS" in done | failed | cancelled) break ;; esac
	sleep 1
done
[ "$STATUS" = done ] || fail "experiment $ID is $STATUS, not done"
curl -fsS "$URL/api/experiments/$ID/runs" >"$WORK/runs.json"
python3 - "$WORK/runs.json" <<'EOF' || fail "the runs did not finish with a final performance and a network"
import json, sys
runs = json.load(open(sys.argv[1]))
assert all(r["status"] == "done" and r["final_performance"] is not None for r in runs), runs
(net,) = [r["network_id"] for r in runs if r["network_id"]]
print("runs:", [(r["learner"], r["episodes_done"], round(r["final_performance"], 2)) for r in runs], "network", net)
open(sys.argv[1] + ".net", "w").write(str(net))
EOF
NET=$(cat "$WORK/runs.json.net")
curl -fsS "$URL/api/networks/$NET/download?format=onnx" -o "$WORK/net.onnx" || fail "network download"
echo "network $NET: $(wc -c <"$WORK/net.onnx") bytes of ONNX"
docker exec "$NAME" sh -c 'ls -l /data' | grep -q 'evonav.db' || fail "no database on the /data volume"

say "Docker's health check"
for _ in $(seq 90); do
	HEALTH=$(docker inspect -f '{{.State.Health.Status}}' "$NAME")
	[ "$HEALTH" = healthy ] && break
	sleep 2
done
[ "$HEALTH" = healthy ] || fail "the container's health check says $HEALTH"
echo "health check: $HEALTH"

say "docker-test passed"
