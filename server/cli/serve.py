"""`evonav serve`: the web service (REST API and OpenAPI docs at /docs) on 127.0.0.1 by default."""

from __future__ import annotations

import argparse
import logging
import sys


def add_parser(sub) -> None:
    p = sub.add_parser(
        "serve",
        help="run the web service: migrates the database, resumes unfinished runs, serves /api and /docs",
        description="Settings also come from EVONAV_* environment variables (EVONAV_DATABASE_URL, EVONAV_DATA_DIR, "
        "EVONAV_WORKERS, EVONAV_EXECUTOR, EVONAV_RAY_ADDRESS, EVONAV_API_TOKEN, limits); command-line options win.",
    )
    p.add_argument("--host", help="bind address (default 127.0.0.1: only this machine)")
    p.add_argument("--port", type=int, help="port (default 8000)")
    p.add_argument("--workers", type=int, help="worker processes, i.e. runs training at once (default 2)")
    p.add_argument("--data-dir", help="where the default SQLite database lives (default ./data)")
    p.add_argument("--log-level", default="info", choices=["debug", "info", "warning", "error"])
    p.set_defaults(run=run)


def shown_url(settings) -> str:
    from sqlalchemy.engine import make_url

    return make_url(settings.database_url).render_as_string(hide_password=True)  # a log is no place for a password


def run(args: argparse.Namespace) -> int:
    import uvicorn

    from server.app import create_app
    from server.cli.listen import PortUnavailable, bind, dashboard_url
    from server.db.lock import DatabaseInUse, DatabaseUnavailable, instance_lock
    from server.executor.choice import ExecutorUnavailable, check
    from server.settings import Settings

    overrides = {k: v for k, v in (("host", args.host), ("port", args.port), ("workers", args.workers),
                                   ("data_dir", args.data_dir)) if v is not None}  # fmt: skip
    settings = Settings(**overrides)
    # Say what is wrong plainly before uvicorn starts (the app takes the lock again for as long as it runs).
    lock = instance_lock(settings.database_url, settings.sqlite_path)
    try:
        check(settings)
        if lock is not None:
            lock.acquire()
            lock.release()
        listening = bind(settings.host, settings.port)
    # in use, unreachable, a data directory we may not write, an executor that is not installed, a taken port
    except (DatabaseInUse, DatabaseUnavailable, PortUnavailable, OSError, ExecutorUnavailable) as e:
        print(f"evonav: error: {e}", file=sys.stderr)
        return 2
    logging.basicConfig(level=args.log_level.upper(), format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    # The live view's viser server listens on an internal port of its own, which the dashboard proxies under
    # /live/; its websockets library announcing that port only misleads a newcomer into opening it.
    logging.getLogger("websockets").setLevel(max(logging.WARNING, logging.getLogger().level))
    url = dashboard_url(listening)
    print(
        f"evonav: the dashboard is at {url} (API docs at {url}docs, live view at {url}live/); database "
        f"{shown_url(settings)}, executor {settings.executor}",
        flush=True,
    )
    app = create_app(settings)
    server = uvicorn.Server(
        uvicorn.Config(
            app,
            host=settings.host,
            port=settings.port,
            log_level=args.log_level,
            timeout_graceful_shutdown=int(settings.cancel_grace_s) + 5,
        )
    )
    # When the database stops being this server's (its file removed or replaced, its lock taken by another
    # server), the supervisor stops writing and asks for this: the same graceful stop as Ctrl-C, then an error.
    app.state.stop_serving = lambda: setattr(server, "should_exit", True)
    server.run(sockets=[listening])
    fatal = getattr(app.state, "fatal", None)
    if fatal:
        print(f"evonav: error: {fatal}; the server stopped without writing anything more", file=sys.stderr)
        return 1
    return 0
