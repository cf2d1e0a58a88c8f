"""How worker processes start: forked from a warm forkserver (the default on Linux), or spawned fresh.

A spawned worker is a new interpreter that imports numpy, pymunk, pydantic and the simulator before its first
episode: about 0.4-0.6 CPU s each time, which on a machine whose cores all train is wall time too. With
`forkserver`, multiprocessing starts one server process, itself a fresh interpreter (started by exec, so it is
never a fork of the caller, which may hold threads: uvicorn's, the supervisor's), which imports the worker's
modules once (`preload`) and then forks a copy of itself for each worker: milliseconds, and the imports' pages
shared. Each worker is still a process of its own, so a kill -9 takes down one run only.

What a forked worker does not see: environment variables the caller sets after the forkserver started (the
forkserver's environment is the caller's when `warm_up` ran). Workers take everything they need with their
task (the run's spec as JSON), so start the forkserver once the caller's settings are fixed; multiprocessing
still hands each worker the caller's sys.path and working directory at each start.

`spawn` stays selectable (EVONAV_WORKER_START=spawn), for platforms without a safe forkserver: Windows has
none, and on macOS forking a process that has loaded the system's frameworks is unsafe, so there the default
is `spawn`, Python's own default.
"""

from __future__ import annotations

import atexit
import contextlib
import multiprocessing as mp
import os
import sys
import time
from collections.abc import Iterable
from multiprocessing import forkserver, util
from multiprocessing.context import BaseContext

START_METHODS = ("forkserver", "spawn")
ENV_VAR = "EVONAV_WORKER_START"

# What every training worker imports: the training loop, its simulator and learners, and numpy's random module
# (imported on the first episode, not by `import numpy`). Nothing of the service or the command line: a worker's
# memory is what it preloads.
TRAINING_MODULES = ("learners.running.training", "learners.running.events", "numpy.random")

_preload: list[str] = []
_reaped_at_exit = False


def default_start_method() -> str:
    if sys.platform.startswith("linux") and "forkserver" in mp.get_all_start_methods():
        return "forkserver"
    return "spawn"


def start_method(requested: str | None = None) -> str:
    """`requested`, else EVONAV_WORKER_START, else the platform's default; an unknown or unavailable one fails."""
    method = requested or os.environ.get(ENV_VAR) or default_start_method()
    if method not in START_METHODS:
        raise ValueError(f"unknown worker start method {method!r}: use one of {', '.join(START_METHODS)}")
    if method not in mp.get_all_start_methods():
        raise ValueError(f"this platform has no {method!r} start method: use spawn ({ENV_VAR}=spawn)")
    return method


def context(method: str, preload: Iterable[str] = TRAINING_MODULES) -> BaseContext:
    """A multiprocessing context that starts workers with `method`; a forkserver's imports include `preload`.

    The forkserver is one per process and shared by all its users: each adds its modules to the list. A list
    that grows after the forkserver started applies from its next start (a worker imports what is missing itself).
    """
    global _reaped_at_exit
    ctx = mp.get_context(method)
    if method == "forkserver":
        if not _reaped_at_exit:
            _reaped_at_exit = True
            # At exit, reap it: it would go by itself, but unreaped, its CPU time and its workers' would be
            # nobody's (getrusage of whoever started this process would not count them).
            atexit.register(stop_forkserver)
        _preload.extend(m for m in preload if m not in _preload)
        ctx.set_forkserver_preload(list(_preload))
    return ctx


def warm_up(ctx: BaseContext) -> None:
    """Start the forkserver now (it imports in the background), so that the first worker does not wait for it."""
    if ctx.get_start_method() == "forkserver":
        forkserver.ensure_running()


def stop_forkserver(timeout_s: float = 5.0) -> bool:
    """Ask this process's forkserver to exit, and reap it, so its CPU time is accounted to this process.

    A forkserver exits when every holder of its "alive" pipe has closed it: this process and the workers it
    forked. So call this once the workers have ended; a worker still alive (another user's, in the same process)
    keeps it running until it exits, and then it goes by itself. True when it has gone (or never ran).
    multiprocessing has no public way to stop it, so this reads its private state.
    """
    server = forkserver._forkserver
    with server._lock:
        pid, alive = server._forkserver_pid, server._forkserver_alive_fd
        if pid is None:
            return True
        os.close(alive)
        address = server._forkserver_address
        server._forkserver_pid = server._forkserver_alive_fd = server._forkserver_address = None
    if address is not None and not util.is_abstract_socket_namespace(address):
        with contextlib.suppress(OSError):
            os.unlink(address)  # its listening socket's file
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            if os.waitpid(pid, os.WNOHANG)[0]:
                return True
        except ChildProcessError:
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.01)
