"""Which executor trains the runs: EVONAV_EXECUTOR=local (worker processes on this machine) or ray (Ray tasks).

Both are an Executor (protocol.py: submit, cancel, kill, watch, poll, shutdown, running, keep_spares) reporting
the same events (events.py), so the supervisor does not know which one it drives. Ray is an optional extra:
without it, `check` says how to get it before the server starts.
"""

from __future__ import annotations

from server.executor.protocol import Executor
from server.settings import Settings

RAY_INSTALL_HINT = "EVONAV_EXECUTOR=ray needs Ray, which is not installed: pip install 'evonav[ray]'"


class ExecutorUnavailable(RuntimeError):
    pass


def check(settings: Settings) -> None:
    """Raise ExecutorUnavailable (with what to do) when the chosen executor cannot run here."""
    if settings.executor == "ray":
        try:
            import ray  # noqa: F401
        except ModuleNotFoundError:
            raise ExecutorUnavailable(RAY_INSTALL_HINT) from None


def build(settings: Settings) -> Executor:
    check(settings)
    if settings.executor == "ray":
        from server.executor.ray_backend import RayExecutor

        return RayExecutor(
            address=settings.ray_address or None,
            cpus=settings.workers,
            batch=settings.curve_batch,
            grace_s=settings.cancel_grace_s,
            nice=settings.worker_nice,
        )
    from server.executor.local import LocalExecutor

    return LocalExecutor(
        batch=settings.curve_batch,
        grace_s=settings.cancel_grace_s,
        nice=settings.worker_nice,
        reuse_runs=settings.worker_reuse_runs,
        idle_s=settings.worker_idle_s,
        start=settings.worker_start,
    )
