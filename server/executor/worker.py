"""The worker process: trains the runs it is given with learners.running.training.execute, sends every event back.

A worker never opens the database. It talks to the server over its own pipe: first it imports the simulator
and learners (so a spare worker can be started before there is a run for it), then waits for an `Assign`
(None: exit), then sends `Started`, the events of `execute` (several to a message, as a list: outbox.py), and at
the end nothing more (`Done` came from execute), `Stopped` (asked to stop) or `Failed` with the traceback
(server/executor/events.py).

After a run that ended with `Done`, and unless its assignment said it was the last, the worker waits for the
next assignment: a warm process starts a run without a second of imports and numba cache loading, which is
a kept worker saves. It trains one run at a time, so a kill -9 still takes down one run only,
and a run that stopped or failed ends its process, so no half-finished state is ever carried into another run.

While its run is watched (the executor says so on the same pipe with `SetWatched`), the worker records an
episode now and then and sends it as a `Frame` on a second pipe of its own, from a thread, latest wins
(server/executor/watching.py): training never waits for a viewer.

It stops cooperatively when its stop flag is set, and by itself when the server has gone away: an orphaned worker
must not keep burning a core. "Gone" is multiprocessing's parent sentinel, a pipe whose other end only the server
holds, so it reaches end-of-file when the server dies however it dies (looked at every 0.2 s: outbox.py). Not the
parent pid: a worker forked by the forkserver (learners/running/worker_start.py) has the forkserver as its parent, and a
forkserver outlives the server for as long as any worker it forked runs. (A pipe that breaks while sending or
receiving says the same.)
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import traceback
from multiprocessing.connection import Connection
from multiprocessing.synchronize import Event

from server.executor.inbox import Inbox

# What a worker imports before its first run; a forkserver preloads it (server/executor/local.py).
MODULES = ("server.executor.events", "server.executor.inbox", "server.executor.outbox", "server.executor.watching")


def main(conn: Connection, stop: Event, nice: int, frames: Connection | None = None) -> None:
    # Ctrl-C in the server's terminal reaches the whole process group; the server decides how its workers stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # Training is batch work and the API is interactive: on a machine whose cores all train, a request should
    # not wait for a time slice behind the workers.
    os.nice(nice)
    try:
        from learners.running.training import RunSpec, execute
        from server.executor.events import Started, Stopped
        from server.executor.outbox import Outbox, StopCheck
        from server.executor.watching import FrameSender, RunWatcher

        server = mp.parent_process()  # the server that started this worker, whichever process forked it
        should_stop = StopCheck(stop, server)
        inbox = Inbox(conn)
        sender = None if frames is None else FrameSender(frames)
        while (task := inbox.next_assignment()) is not None:
            spec = RunSpec.model_validate_json(task.spec_json)
            watcher = None if sender is None else RunWatcher(task.run_id, inbox, sender)
            conn.send(Started(os.getpid()))
            outbox = Outbox(conn.send)
            try:
                finished = execute(
                    spec, outbox, checkpoint=task.checkpoint, should_stop=should_stop, batch=task.batch, watcher=watcher
                )
            finally:
                outbox.flush()  # whatever was trained before an error is reported too, before Failed
            inbox.watched.pop(task.run_id, None)
            if not finished:
                conn.send(Stopped())
                return
            if task.last:
                return
    except (EOFError, BrokenPipeError, ConnectionResetError):
        pass  # the server is gone: there is nobody to report to
    except BaseException:
        error = traceback.format_exc()
        # Even when the imports above were what failed: the run fails with the traceback rather than dying.
        with contextlib.suppress(Exception):
            from server.executor.events import Failed

            conn.send(Failed(error))
    finally:
        conn.close()
