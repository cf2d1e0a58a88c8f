# A real PostgreSQL server for the storage and service tests, on loopback, in a temporary directory.
# Sourced by .ci/run (bash); also usable by hand: `source .ci/setup.d/20-postgres.sh && make test EXTRAS=...`.
# Exports EVONAV_TEST_POSTGRES_URL (a superuser's URL: the tests create a database per test) and
# EVONAV_REQUIRE_POSTGRES=1, so the PostgreSQL tests fail instead of skipping when the server is not there;
# adds `postgres` to EXTRAS so `make test` installs the driver. The server is stopped when the shell exits.

evonav_pg_bin() {
	local d
	for d in /usr/lib/postgresql/*/bin; do
		if [ -x "$d/initdb" ]; then echo "$d"; fi
	done | sort -V | tail -n 1
}

if [ -z "$(evonav_pg_bin)" ]; then
	echo "installing Debian's postgresql"
	apt-get update -qq
	DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends postgresql >/dev/null
fi
EVONAV_PG_BIN="$(evonav_pg_bin)"
EVONAV_PG_DIR="$(mktemp -d /tmp/evonav-pg.XXXXXX)"
EVONAV_PG_PORT="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"

# initdb and postgres refuse to run as root: as root, run them as the package's `postgres` user.
if [ "$(id -u)" = 0 ]; then
	id postgres >/dev/null 2>&1 || useradd --system --home-dir "$EVONAV_PG_DIR" --shell /usr/sbin/nologin postgres
	chown postgres "$EVONAV_PG_DIR"
	evonav_pg_as() { runuser -u postgres -- "$@"; }
else
	evonav_pg_as() { "$@"; }
fi

# Trust on loopback only (the server listens nowhere else): a throwaway test server needs no password.
evonav_pg_as "$EVONAV_PG_BIN/initdb" -D "$EVONAV_PG_DIR/data" -U evonav --auth=trust --encoding=UTF8 \
	--no-instructions >"$EVONAV_PG_DIR/initdb.log" 2>&1 || {
	cat "$EVONAV_PG_DIR/initdb.log"
	return 1
}
evonav_pg_as "$EVONAV_PG_BIN/pg_ctl" -D "$EVONAV_PG_DIR/data" -l "$EVONAV_PG_DIR/server.log" -w -t 60 \
	-o "-c listen_addresses=127.0.0.1 -p $EVONAV_PG_PORT -k $EVONAV_PG_DIR -c fsync=off -c max_connections=200" \
	start >/dev/null || {
	cat "$EVONAV_PG_DIR/server.log"
	return 1
}
evonav_pg_as "$EVONAV_PG_BIN/createdb" -h 127.0.0.1 -p "$EVONAV_PG_PORT" -U evonav evonav_test

# Stop it when the shell that sourced this ends. A watcher, not an EXIT trap: a trap would replace the trap of
# whoever sourced this.
(
	while kill -0 "$$" 2>/dev/null; do sleep 2; done
	evonav_pg_as "$EVONAV_PG_BIN/pg_ctl" -D "$EVONAV_PG_DIR/data" -m fast stop
	rm -rf "$EVONAV_PG_DIR"
) >/dev/null 2>&1 </dev/null &
disown

export EVONAV_TEST_POSTGRES_URL="postgresql+psycopg://evonav@127.0.0.1:$EVONAV_PG_PORT/evonav_test"
export EVONAV_REQUIRE_POSTGRES=1
export EXTRAS="${EXTRAS:-test},postgres"
echo "PostgreSQL $("$EVONAV_PG_BIN/postgres" --version | awk '{print $3}') on 127.0.0.1:$EVONAV_PG_PORT ($EVONAV_PG_DIR)"
