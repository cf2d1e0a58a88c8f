"""The tests' side of learners/running/gate.py: hold runs before an episode, see them held, release them.

A test that needs a run in flight holds it instead of hoping it is long enough:

    gate = Gate(tmp_path / "gate")
    gate.hold(40)
    server = live_server(test_gate_dir=gate.directory)  # every run of this server is held before episode 40
    ...                                                  # create the experiment
    gate.wait_held(40)                                   # a run has trained (and reported) 40 episodes, and waits
    ...                                                  # cancel it, kill its worker, fill the disk, watch it
    gate.release(40)

`gate.pace(0.02)` makes every run wait 20 ms before each episode instead, for a test that watches one train.

Processes see the gate through EVONAV_TEST_GATE_DIR (`gate.env`), which a server (and the command line, which
drives the same executor) hands its workers.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Collection, Iterator
from pathlib import Path

from learners.running.gate import ENV


def pid_alive(pid: int) -> bool:
    """True while `pid` runs (a zombie, dead but not yet reaped by its parent, counts as ended)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):
        return False


class Gate:
    def __init__(self, directory: Path) -> None:
        self.directory = directory
        directory.mkdir(parents=True, exist_ok=True)

    @property
    def env(self) -> dict[str, str]:
        return {ENV: str(self.directory)}

    def hold(self, *episodes: int) -> Gate:
        """Hold every run before each of `episodes` (after that many episodes) until released."""
        for k in episodes:
            (self.directory / f"hold-{k}").touch()
        return self

    @contextlib.contextmanager
    def holding(self, *episodes: int) -> Iterator[Gate]:
        """Hold at `episodes` for the block, and release them however it ends (a gate shared by several tests)."""
        self.hold(*episodes)
        try:
            yield self
        finally:
            self.release(*episodes)

    def pace(self, seconds: float) -> Gate:
        """Every run waits `seconds` before each episode (0: full speed again): a run that trains slowly but surely."""
        path = self.directory / "pace"
        if seconds > 0:
            path.write_text(repr(seconds))
        else:
            path.unlink(missing_ok=True)
        return self

    def release(self, *episodes: int) -> None:
        """Release the holds at `episodes`; when none is named, every hold and the pace."""
        names = [f"hold-{k}" for k in episodes] or [p.name for p in self.directory.glob("hold-*")] + ["pace"]
        for name in names:
            (self.directory / name).unlink(missing_ok=True)

    def held(self, episode: int) -> list[int]:
        """The process ids of the runs held before `episode` now (a process killed while held leaves its file)."""
        pids = (int(p.name.rsplit("-", 1)[1]) for p in self.directory.glob(f"held-{episode}-*"))
        return sorted(pid for pid in pids if pid_alive(pid))

    def wait_held(
        self, episode: int, count: int = 1, timeout: float = 120.0, besides: Collection[int] = ()
    ) -> list[int]:
        """Wait until `count` runs are held before `episode` in processes other than `besides` (say, ones just
        killed, which may not have died yet); their process ids."""
        deadline = time.monotonic() + timeout
        while len(pids := [p for p in self.held(episode) if p not in besides]) < count:
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out after {timeout} s waiting for {count} run(s) held before episode "
                                     f"{episode} (held: {pids})")  # fmt: skip
            time.sleep(0.05)
        return pids
