"""The worker process: trains the runs it is given with learners.training.execute, sends every event back.

A worker never opens the database. It talks to the server over its own pipe: first it imports the simulator
and learners (so a spare worker can be started before there is a run for it), then waits for an assignment
(None: exit), then sends {"type": "started", "pid"}, the events of `execute`, and at the end nothing more
(`done` came from execute), {"type": "stopped"} (asked to stop) or {"type": "failed", "error": traceback}.

After a run that ended with `done`, and unless its assignment said it was the last, the worker waits for the
next assignment: a warm process starts a run without a second of imports and numba cache loading, which is
what `evonav train`'s pool saves too. It trains one run at a time, so a kill -9 still takes down one run only,
and a run that stopped or failed ends its process, so no half-finished state is ever carried into another run.

While its run is watched (the executor says so on the same pipe, {"watch": bool, "run_id"}), the worker
records an episode now and then and sends it as a frame ({"type": "frame", "run_id", "episode", "point",
"summary", "trajectory"}) on a second pipe of its own, from a thread, latest wins (server/executor/watching.py):
training never waits for a viewer.

It stops cooperatively when its stop flag is set, and by itself when the server has gone away (its parent pid
changes, or the pipe breaks): an orphaned worker must not keep burning a core.
"""

from __future__ import annotations

import contextlib
import os
import signal
import traceback
from multiprocessing.connection import Connection
from multiprocessing.synchronize import Event


def main(conn: Connection, stop: Event, parent_pid: int, nice: int, frames: Connection | None = None) -> None:
    # Ctrl-C in the server's terminal reaches the whole process group; the server decides how its workers stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # Training is batch work and the API is interactive: on a machine whose cores all train, a request should
    # not wait for a time slice behind the workers.
    os.nice(nice)
    try:
        from learners.training import RunSpec, execute
        from server.executor.watching import FrameSender, Inbox, RunWatcher

        def should_stop() -> bool:
            return stop.is_set() or os.getppid() != parent_pid

        inbox = Inbox(conn)
        sender = None if frames is None else FrameSender(frames)
        while (assignment := inbox.next_assignment()) is not None:
            spec = RunSpec.model_validate_json(assignment["spec"])
            run_id = assignment.get("run_id")
            watcher = None if sender is None or run_id is None else RunWatcher(run_id, inbox, sender)
            conn.send({"type": "started", "pid": os.getpid()})
            finished = execute(
                spec,
                conn.send,
                checkpoint=assignment["checkpoint"],
                should_stop=should_stop,
                batch=assignment["batch"],
                watcher=watcher,
            )
            inbox.watched.pop(run_id, None)
            if not finished:
                conn.send({"type": "stopped"})
                return
            if assignment.get("last", True):
                return
    except (EOFError, BrokenPipeError, ConnectionResetError):
        pass  # the server is gone: there is nobody to report to
    except BaseException:
        with contextlib.suppress(OSError):
            conn.send({"type": "failed", "error": traceback.format_exc()})
    finally:
        conn.close()
